#!/usr/bin/env python3
"""Writes the small animated glTF scenes of the animation tests (scenes/anim/):

  trs.gltf         a node hierarchy with translation, rotation and scale channels in each
                   interpolation (STEP, LINEAR with a quaternion sign flip, CUBICSPLINE), and a
                   camera under an animated node
  skin_morph.gltf  a two-joint skinned bar bending (inverse bind matrices, JOINTS_0/WEIGHTS_0)
                   and a quad with two morph targets (POSITION and NORMAL) whose weights animate

Usage: tools/make_anim_scenes.py OUT_DIR (or --bench OUT_DIR: skin_10k.gltf, the same bar with
10,000 triangles, for the pose benchmark). Buffers are embedded as data URIs; the output is
deterministic, so the committed files are this script's output.
"""
import base64
import json
import math
import struct
import sys


class Builder:
    def __init__(self):
        self.data = bytearray()
        self.views = []
        self.accessors = []

    def accessor(self, values, kind, comps, ctype=5126, target=None, minmax=False):
        """Appends a tightly packed accessor of `kind` (SCALAR, VEC3, ...); returns its index."""
        while len(self.data) % 4:
            self.data.append(0)
        fmt = {5126: "f", 5123: "H", 5121: "B"}[ctype]
        flat = [x for v in values for x in (v if isinstance(v, (list, tuple)) else [v])]
        offset = len(self.data)
        self.data += struct.pack("<%d%s" % (len(flat), fmt), *flat)
        view = {"buffer": 0, "byteOffset": offset, "byteLength": len(self.data) - offset}
        if target:
            view["target"] = target
        self.views.append(view)
        acc = {"bufferView": len(self.views) - 1, "componentType": ctype, "count": len(values), "type": kind}
        if minmax:
            rows = [v if isinstance(v, (list, tuple)) else [v] for v in values]
            acc["min"] = [min(v[i] for v in rows) for i in range(comps)]
            acc["max"] = [max(v[i] for v in rows) for i in range(comps)]
        self.accessors.append(acc)
        return len(self.accessors) - 1

    def finish(self, doc):
        doc["asset"] = {"version": "2.0", "generator": "whitted tools/make_anim_scenes.py"}
        doc["buffers"] = [{"byteLength": len(self.data),
                           "uri": "data:application/octet-stream;base64," + base64.b64encode(bytes(self.data)).decode()}]
        doc["bufferViews"] = self.views
        doc["accessors"] = self.accessors
        return doc


def box(b):
    """A unit cube centred on the origin: positions, normals, indices accessors."""
    pos, nrm, idx = [], [], []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            n = [0.0, 0.0, 0.0]
            n[axis] = sign
            u = [0.0, 0.0, 0.0]
            v = [0.0, 0.0, 0.0]
            u[(axis + 1) % 3] = 1.0
            v[(axis + 2) % 3] = 1.0
            base = len(pos)
            for a, c in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                pos.append([0.5 * (n[i] + a * u[i] + c * v[i]) for i in range(3)])
                nrm.append(n)
            quad = [base, base + 1, base + 2, base, base + 2, base + 3]
            if sign < 0:
                quad = [base, base + 2, base + 1, base, base + 3, base + 2]
            idx += quad
    return (b.accessor(pos, "VEC3", 3, minmax=True), b.accessor(nrm, "VEC3", 3),
            b.accessor(idx, "SCALAR", 1, ctype=5123))


def ground(b, size=6.0):
    pos = [[-size, 0, -size], [size, 0, -size], [size, 0, size], [-size, 0, size]]
    nrm = [[0, 1, 0]] * 4
    return (b.accessor(pos, "VEC3", 3, minmax=True), b.accessor(nrm, "VEC3", 3),
            b.accessor([0, 2, 1, 0, 3, 2], "SCALAR", 1, ctype=5123))


def prim(acc, material):
    p, n, i = acc
    return {"attributes": {"POSITION": p, "NORMAL": n}, "indices": i, "material": material}


def quat(axis, degrees):
    h = math.radians(degrees) / 2
    l = math.sqrt(sum(a * a for a in axis))
    return [axis[0] / l * math.sin(h), axis[1] / l * math.sin(h), axis[2] / l * math.sin(h), math.cos(h)]


MATERIALS = [
    {"name": "red", "pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.2, 0.2, 1], "metallicFactor": 0}},
    {"name": "green", "pbrMetallicRoughness": {"baseColorFactor": [0.2, 0.7, 0.3, 1], "metallicFactor": 0}},
    {"name": "blue", "pbrMetallicRoughness": {"baseColorFactor": [0.2, 0.3, 0.8, 1], "metallicFactor": 0}},
    {"name": "floor", "pbrMetallicRoughness": {"baseColorFactor": [0.7, 0.7, 0.7, 1], "metallicFactor": 0}},
]


def trs_scene():
    b = Builder()
    cube = box(b)
    floor = ground(b)
    meshes = [{"name": "cube_red", "primitives": [prim(cube, 0)]},
              {"name": "cube_green", "primitives": [prim(cube, 1)]},
              {"name": "cube_blue", "primitives": [prim(cube, 2)]},
              {"name": "floor", "primitives": [prim(floor, 3)]}]
    nodes = [
        {"name": "floor", "mesh": 3},
        {"name": "step", "mesh": 0, "translation": [-2.5, 0.5, 0]},
        {"name": "linear", "mesh": 1, "translation": [0, 0.8, 0], "children": [3]},
        {"name": "child", "mesh": 2, "translation": [0, 1.0, 0], "scale": [0.5, 0.5, 0.5]},
        {"name": "cubic", "mesh": 0, "translation": [2.5, 0.5, 0]},
        {"name": "rig", "translation": [0, 2.5, 9], "children": [6]},
        {"name": "eye", "camera": 0, "rotation": quat([1, 0, 0], -12)},
    ]
    t3 = b.accessor([0.0, 1.0, 2.0], "SCALAR", 1, minmax=True)
    t4 = b.accessor([0.0, 0.7, 1.3, 2.0], "SCALAR", 1, minmax=True)
    step_out = b.accessor([[-2.5, 0.5, 0], [-2.5, 1.5, 0], [-2.5, 0.5, 1]], "VEC3", 3)
    # Rotation keys about y; the third key is the negated quaternion of 200 degrees, so slerp
    # must take the shorter arc (q and -q are one rotation).
    q = [quat([0, 1, 0], 0), quat([0, 1, 0], 100), [-c for c in quat([0, 1, 0], 200)], quat([1, 1, 0], 300)]
    rot_out = b.accessor(q, "VEC4", 4)
    # CUBICSPLINE: in-tangent, value, out-tangent per key.
    cubic_t = [[0, 0, 0], [2.5, 0.5, 0], [0, 3, 0],
               [0, -2, 1], [2.5, 1.8, 0.5], [1, 0, -1],
               [0, 0, 0], [2.0, 0.5, -1], [0, 0, 0]]
    cubic_out = b.accessor(cubic_t, "VEC3", 3)
    cubic_s = [[0, 0, 0], [1, 1, 1], [1, 0, 0],
               [0.5, 0.5, 0.5], [0.6, 1.4, 0.8], [0, 0, 0],
               [0, 0, 0], [1.2, 0.7, 1.2], [0, 0, 0]]
    scale_out = b.accessor(cubic_s, "VEC3", 3)
    cam_out = b.accessor([[0, 2.5, 9], [1.5, 3.0, 8], [-1, 2.0, 9.5]], "VEC3", 3)
    child_rot = b.accessor([quat([0, 0, 1], 0), quat([0, 0, 1], 90), quat([0, 0, 1], 45)], "VEC4", 4)
    anims = [
        {"name": "objects",
         "samplers": [{"input": t3, "output": step_out, "interpolation": "STEP"},
                      {"input": t4, "output": rot_out},
                      {"input": t3, "output": cubic_out, "interpolation": "CUBICSPLINE"},
                      {"input": t3, "output": scale_out, "interpolation": "CUBICSPLINE"},
                      {"input": t3, "output": child_rot, "interpolation": "LINEAR"}],
         "channels": [{"sampler": 0, "target": {"node": 1, "path": "translation"}},
                      {"sampler": 1, "target": {"node": 2, "path": "rotation"}},
                      {"sampler": 2, "target": {"node": 4, "path": "translation"}},
                      {"sampler": 3, "target": {"node": 4, "path": "scale"}},
                      {"sampler": 4, "target": {"node": 3, "path": "rotation"}}]},
        {"name": "camera",
         "samplers": [{"input": t3, "output": cam_out}],
         "channels": [{"sampler": 0, "target": {"node": 5, "path": "translation"}}]},
    ]
    doc = {"scene": 0, "scenes": [{"nodes": [0, 1, 2, 4, 5]}], "nodes": nodes, "meshes": meshes,
           "materials": MATERIALS, "animations": anims,
           "cameras": [{"type": "perspective", "perspective": {"yfov": 0.7, "znear": 0.1}}]}
    return b.finish(doc)


def skin_morph_scene(rings=9):
    b = Builder()
    floor = ground(b)
    # A bar along x from 0 to 4, 0.5 thick, `rings` rings of 4 vertices (9: the test scene;
    # 1251: 10,000 triangles, the pose benchmark); joint 0 at x = 0, joint 1 at x = 2, weights
    # blending across the middle.
    pos, nrm, joints, weights, idx = [], [], [], [], []
    corners = [(-0.25, -0.25), (0.25, -0.25), (0.25, 0.25), (-0.25, 0.25)]
    for r in range(rings):
        x = 4.0 * r / (rings - 1)
        w1 = min(max((x - 1.0) / 2.0, 0.0), 1.0)
        for (y, z) in corners:
            pos.append([x, y, z])
            l = math.hypot(y, z)
            nrm.append([0.0, y / l, z / l])
            joints.append([0, 1, 0, 0])
            weights.append([1.0 - w1, w1, 0.0, 0.0])
    for r in range(rings - 1):
        for c in range(4):
            a, bb = r * 4 + c, r * 4 + (c + 1) % 4
            a2, b2 = a + 4, bb + 4
            idx += [a, bb, b2, a, b2, a2]
    bar = {"attributes": {"POSITION": b.accessor(pos, "VEC3", 3, minmax=True),
                          "NORMAL": b.accessor(nrm, "VEC3", 3),
                          "JOINTS_0": b.accessor(joints, "VEC4", 4, ctype=5121),
                          "WEIGHTS_0": b.accessor(weights, "VEC4", 4)},
           "indices": b.accessor(idx, "SCALAR", 1, ctype=5123), "material": 0}
    # Inverse bind matrices (column-major): the joints sit at x = 0 and x = 2 in bind pose,
    # the skeleton's root node at (-2, 0.6, 0).
    ibm = [[1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 2, -0.6, 0, 1],
           [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, -0.6, 0, 1]]
    ibm_acc = b.accessor(ibm, "MAT4", 16)
    # A quad with two morph targets: one lifts its far edge, one bulges its centre vertex.
    qpos = [[-1, 0, -1], [1, 0, -1], [1, 0, 1], [-1, 0, 1], [0, 0, 0]]
    qn = [[0, 1, 0]] * 5
    qidx = [0, 4, 1, 1, 4, 2, 2, 4, 3, 3, 4, 0]
    lift = [[0, 1, 0], [0, 1, 0], [0, 0, 0], [0, 0, 0], [0, 0.5, 0]]
    lift_n = [[0, 0.4, 0.6], [0, 0.4, 0.6], [0, 0, 0], [0, 0, 0], [0, 0.2, 0.3]]
    bulge = [[0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 1.2, 0]]
    quad = {"attributes": {"POSITION": b.accessor(qpos, "VEC3", 3, minmax=True),
                           "NORMAL": b.accessor(qn, "VEC3", 3)},
            "indices": b.accessor(qidx, "SCALAR", 1, ctype=5123), "material": 2,
            "targets": [{"POSITION": b.accessor(lift, "VEC3", 3, minmax=True), "NORMAL": b.accessor(lift_n, "VEC3", 3)},
                        {"POSITION": b.accessor(bulge, "VEC3", 3, minmax=True)}]}
    meshes = [{"name": "floor", "primitives": [prim(floor, 3)]},
              {"name": "bar", "primitives": [bar]},
              {"name": "morph_quad", "primitives": [quad], "weights": [0.2, 0.0]}]
    nodes = [
        {"name": "floor", "mesh": 0},
        {"name": "bar", "mesh": 1, "skin": 0, "translation": [5, 5, 5]},  # ignored: skinned
        {"name": "root", "translation": [-2, 0.6, 0], "children": [3]},
        {"name": "joint0", "children": [4]},
        {"name": "joint1", "translation": [2, 0, 0]},
        {"name": "quad", "mesh": 2, "translation": [0, 0.3, 2.5]},
    ]
    t = b.accessor([0.0, 1.0, 2.0], "SCALAR", 1, minmax=True)
    j0 = b.accessor([quat([0, 0, 1], 0), quat([0, 0, 1], 20), quat([0, 1, 0], 30)], "VEC4", 4)
    j1 = b.accessor([quat([0, 0, 1], 0), quat([0, 0, 1], 60), quat([0, 0, 1], -45)], "VEC4", 4)
    w = b.accessor([0.0, 0.0, 1.0, 0.5, 0.3, 1.0], "SCALAR", 1)
    anims = [{"name": "bend",
              "samplers": [{"input": t, "output": j0}, {"input": t, "output": j1}],
              "channels": [{"sampler": 0, "target": {"node": 3, "path": "rotation"}},
                           {"sampler": 1, "target": {"node": 4, "path": "rotation"}}]},
             {"name": "morph",
              "samplers": [{"input": t, "output": w}],
              "channels": [{"sampler": 0, "target": {"node": 5, "path": "weights"}}]}]
    doc = {"scene": 0, "scenes": [{"nodes": [0, 1, 2, 5]}], "nodes": nodes, "meshes": meshes,
           "materials": MATERIALS, "animations": anims,
           "skins": [{"joints": [3, 4], "inverseBindMatrices": ibm_acc, "skeleton": 2}]}
    return b.finish(doc)


def main():
    if len(sys.argv) == 3 and sys.argv[1] == "--bench":
        # The pose benchmark's scene: the skinned bar with 10,000 triangles (docs/animation.md).
        with open(sys.argv[2] + "/skin_10k.gltf", "w") as f:
            json.dump(skin_morph_scene(rings=1251), f)
        return
    if len(sys.argv) != 2:
        sys.exit("usage: make_anim_scenes.py OUT_DIR | --bench OUT_DIR")
    for name, doc in (("trs.gltf", trs_scene()), ("skin_morph.gltf", skin_morph_scene())):
        with open(sys.argv[1] + "/" + name, "w") as f:
            json.dump(doc, f, indent=1)
            f.write("\n")


if __name__ == "__main__":
    main()
