#!/usr/bin/env python3
"""The animation's correctness measure: for each glTF file and time, renders the file with
`whitted render FILE --time T` and the same file posed at T and saved static by
tools/gltf_pose.py (an independent sampler), and prints the PSNR of the two linear HDR images
(and of their depth AOVs). Fails (exit 1) when one is below --min-db.

Usage: tools/anim_check.py WHITTED [--times 0,0.4,...] [--size WxH] [--min-db 60] FILE.gltf...
"""
import argparse
import json
import math
import os
import struct
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))


def read_pfm(path):
    with open(path, "rb") as f:
        kind = f.readline().strip()
        w, h = map(int, f.readline().split())
        scale = float(f.readline())
        comps = 3 if kind == b"PF" else 1
        data = f.read()
    fmt = ("<" if scale < 0 else ">") + "%df" % (w * h * comps)
    return list(struct.unpack(fmt, data[: 4 * w * h * comps]))


def has_camera(path):
    with open(path) as f:
        doc = json.load(f)
    return any("camera" in n for n in doc.get("nodes", []))


def psnr(a, b, peak=None):
    """PSNR in dB; infinite values (misses in depth) must agree and are left out."""
    pairs = [(x, y) for x, y in zip(a, b) if not (math.isinf(x) and math.isinf(y))]
    if any(math.isinf(x) or math.isinf(y) for x, y in pairs):
        return -math.inf
    if not pairs:
        return math.inf
    mse = sum((x - y) ** 2 for x, y in pairs) / len(pairs)
    peak = peak or max(1e-12, max(abs(x) for x, _ in pairs))
    return math.inf if mse == 0 else 10 * math.log10(peak * peak / mse)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("whitted")
    ap.add_argument("files", nargs="+")
    ap.add_argument("--times", default="0,0.3,0.75,1.2,1.9,2.5")
    ap.add_argument("--size", default="96x64")
    ap.add_argument("--min-db", type=float, default=60.0)
    ap.add_argument("--whitted-args", default="", help="extra render options, space-separated")
    args = ap.parse_args()
    w, h = args.size.split("x")
    worst = math.inf
    print("%-44s %7s %10s %10s" % ("file", "time", "beauty dB", "depth dB"))
    with tempfile.TemporaryDirectory() as tmp:
        for path in args.files:
            for t in [float(x) for x in args.times.split(",")]:
                static = os.path.join(tmp, "posed.gltf")
                subprocess.run([sys.executable, os.path.join(HERE, "gltf_pose.py"), path, repr(t), static],
                               check=True)
                images = {}
                # One camera for both (a file without one is framed differently at each time):
                # the file's, or one framing the posed scene's bounds.
                info = json.loads(subprocess.run([args.whitted, "info", static], check=True,
                                                 capture_output=True, text=True).stdout)
                lo, hi = info["bounds_min"], info["bounds_max"]
                centre = [(a + b) / 2 for a, b in zip(lo, hi)]
                radius = max(1e-3, math.dist(lo, hi) / 2)
                eye = [centre[0], centre[1] + 0.9 * radius, centre[2] + 2.6 * radius]
                view = [] if has_camera(path) else ["--from", ",".join(map(repr, eye)), "--at",
                                                    ",".join(map(repr, centre))]
                for name, src, extra in (("anim", path, ["--time", repr(t)]), ("static", static, [])):
                    hdr, depth = os.path.join(tmp, name + ".pfm"), os.path.join(tmp, name + "_d.pfm")
                    cmd = [args.whitted, "render", src, "--width", w, "--height", h, "--hdr", hdr, "--depth",
                           depth, "--no-progress"] + extra + view + args.whitted_args.split()
                    subprocess.run(cmd, check=True)
                    images[name] = (read_pfm(hdr), read_pfm(depth))
                beauty = psnr(images["anim"][0], images["static"][0], peak=1.0)
                dep = psnr(images["anim"][1], images["static"][1])
                worst = min(worst, beauty, dep)
                print("%-44s %7.3f %10.1f %10.1f" % (os.path.basename(path), t, beauty, dep))
    print("worst: %.1f dB (threshold %.1f)" % (worst, args.min_db))
    sys.exit(0 if worst >= args.min_db else 1)


if __name__ == "__main__":
    main()
