#!/usr/bin/env python3
"""Writes a glTF file posed at a time, as a static file: every animation channel sampled at
TIME and written into its node (translation, rotation, scale, weights), the animations removed,
buffers and images embedded as data URIs. Skins and morph targets stay: the static file is
skinned by its posed joints and morphed by its posed weights.

It is the independent reference of `whitted render FILE --time TIME` (the animation tests and
`tools/anim_check.sh` compare the two renders): its samplers are written here from the glTF 2.0
specification ("Animations", Appendix C), not shared with the renderer's C++.

Usage: tools/gltf_pose.py IN.gltf TIME OUT.gltf [--animation N|NAME]
"""
import argparse
import base64
import json
import math
import os
import struct
import sys

COMPONENT = {5120: ("b", 1, 127.0), 5121: ("B", 1, 255.0), 5122: ("h", 2, 32767.0),
             5123: ("H", 2, 65535.0), 5125: ("I", 4, None), 5126: ("f", 4, None)}
WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}


def load_buffers(doc, base):
    out = []
    for buf in doc.get("buffers", []):
        uri = buf["uri"]
        if uri.startswith("data:"):
            out.append(base64.b64decode(uri.split(",", 1)[1]))
        else:
            with open(os.path.join(base, uri), "rb") as f:
                out.append(f.read())
    return out


def read_accessor(doc, buffers, index):
    """The accessor's elements as lists of floats (normalized integers decoded)."""
    a = doc["accessors"][index]
    fmt, size, norm = COMPONENT[a["componentType"]]
    n = WIDTH[a["type"]]
    view = doc["bufferViews"][a["bufferView"]]
    data = buffers[view["buffer"]]
    stride = view.get("byteStride") or size * n
    start = view.get("byteOffset", 0) + a.get("byteOffset", 0)
    rows = []
    for i in range(a["count"]):
        vals = struct.unpack_from("<%d%s" % (n, fmt), data, start + i * stride)
        if a.get("normalized") and norm:
            vals = [max(v / norm, -1.0) for v in vals]
        rows.append([float(v) for v in vals])
    return rows


def sample(times, values, interp, t, rotation):
    """The sampler's value at t; values are rows (CUBICSPLINE: in, value, out per key)."""
    cubic = interp == "CUBICSPLINE"
    val = (lambda k: values[3 * k + 1]) if cubic else (lambda k: values[k])
    if t <= times[0] or len(times) == 1:
        return norm4(val(0)) if rotation else val(0)
    if t >= times[-1]:
        return norm4(val(len(times) - 1)) if rotation else val(len(times) - 1)
    k = 0
    while not (times[k] <= t < times[k + 1]):
        k += 1
    td = times[k + 1] - times[k]
    s = (t - times[k]) / td
    if interp == "STEP":
        out = val(k)
    elif interp == "LINEAR" and rotation:
        out = slerp(val(k), val(k + 1), s)
    elif interp == "LINEAR":
        out = [a + s * (b - a) for a, b in zip(val(k), val(k + 1))]
    else:
        p0, m0 = values[3 * k + 1], values[3 * k + 2]
        p1, m1 = values[3 * (k + 1) + 1], values[3 * (k + 1)]
        s2, s3 = s * s, s * s * s
        out = [(2 * s3 - 3 * s2 + 1) * a + (s3 - 2 * s2 + s) * td * b + (-2 * s3 + 3 * s2) * c + (s3 - s2) * td * d
               for a, b, c, d in zip(p0, m0, p1, m1)]
    return norm4(out) if rotation else out


def norm4(q):
    l = math.sqrt(sum(c * c for c in q))
    return [c / l for c in q]


def slerp(a, b, s):
    d = sum(x * y for x, y in zip(a, b))
    if d < 0:
        b, d = [-c for c in b], -d
    if d > 0.9995:
        return norm4([x + s * (y - x) for x, y in zip(a, b)])
    th = math.acos(min(d, 1.0))
    wa, wb = math.sin((1 - s) * th) / math.sin(th), math.sin(s * th) / math.sin(th)
    return [wa * x + wb * y for x, y in zip(a, b)]


def embed_images(doc, base):
    for img in doc.get("images", []):
        uri = img.get("uri")
        if uri and not uri.startswith("data:"):
            mime = "image/png" if uri.lower().endswith(".png") else "image/jpeg"
            with open(os.path.join(base, uri), "rb") as f:
                img["uri"] = "data:%s;base64,%s" % (mime, base64.b64encode(f.read()).decode())


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("input")
    ap.add_argument("time", type=float)
    ap.add_argument("output")
    ap.add_argument("--animation")
    args = ap.parse_args()
    if not args.input.lower().endswith(".gltf"):
        sys.exit("gltf_pose.py: %s: only .gltf files" % args.input)
    base = os.path.dirname(os.path.abspath(args.input))
    with open(args.input) as f:
        doc = json.load(f)
    buffers = load_buffers(doc, base)
    anims = doc.get("animations", [])
    chosen = range(len(anims))
    if args.animation is not None:
        chosen = [int(args.animation)] if args.animation.isdigit() else \
            [i for i, a in enumerate(anims) if a.get("name") == args.animation]
    for ai in chosen:
        anim = anims[ai]
        for ch in anim["channels"]:
            node = ch["target"].get("node")
            path = ch["target"]["path"]
            if node is None or path not in ("translation", "rotation", "scale", "weights"):
                continue
            smp = anim["samplers"][ch["sampler"]]
            times = [r[0] for r in read_accessor(doc, buffers, smp["input"])]
            rows = read_accessor(doc, buffers, smp["output"])
            interp = smp.get("interpolation", "LINEAR")
            if path == "weights":  # SCALAR rows: regroup per key
                per = len(rows) // len(times) // (3 if interp == "CUBICSPLINE" else 1)
                rows = [[r[0] for r in rows[i:i + per]] for i in range(0, len(rows), per)]
            v = sample(times, rows, interp, args.time, path == "rotation")
            doc["nodes"][node][path] = v
    doc.pop("animations", None)
    for buf, data in zip(doc.get("buffers", []), buffers):
        buf["uri"] = "data:application/octet-stream;base64," + base64.b64encode(data).decode()
    embed_images(doc, base)
    with open(args.output + ".tmp", "w") as f:
        json.dump(doc, f)
    os.replace(args.output + ".tmp", args.output)


if __name__ == "__main__":
    main()
