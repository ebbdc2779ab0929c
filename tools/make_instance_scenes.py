#!/usr/bin/env python3
"""Writes the glTF scenes of the instancing tests and benchmarks (docs/instances.md).

  scenes/instances/instances.gltf
      one smooth sphere mesh drawn by a node hierarchy (rotation, non-uniform scale) and by 16
      EXT_mesh_gpu_instancing instances, a glass box drawn twice (KHR_materials_transmission
      with a volume: a medium the rays enter and leave), a mirrored node (negative scale: the
      loader flattens it), a floor, a camera and a point light

Usage: tools/make_instance_scenes.py OUT_DIR, or --bench OUT_DIR for the benchmarks' scenes:

  instances_4096.gltf  4096 nodes drawing one 20,480-triangle sphere (issue 27's memory target)
  moving_10k.gltf      10,000 nodes drawing one 80-triangle sphere, each with a translation
                       animation (the per-frame top-level rebuild)

Buffers are embedded as data URIs; the output is deterministic, so the committed file is this
script's output.
"""
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from make_anim_scenes import Builder, box, ground, prim, quat  # noqa: E402


def icosphere(levels):
    """Positions (unit radius), normals and triangles of a subdivided icosahedron: 20 * 4^levels."""
    t = (1.0 + math.sqrt(5.0)) / 2.0
    verts = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t), (0, 1, -t),
             (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    verts = [tuple(c / math.sqrt(sum(x * x for x in v)) for c in v) for v in verts]
    faces = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2),
             (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5),
             (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    for _ in range(levels):
        cache = {}

        def mid(a, b):
            key = (min(a, b), max(a, b))
            if key not in cache:
                m = [(verts[a][i] + verts[b][i]) / 2 for i in range(3)]
                l = math.sqrt(sum(x * x for x in m))
                verts.append(tuple(x / l for x in m))
                cache[key] = len(verts) - 1
            return cache[key]

        out = []
        for a, b, c in faces:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            out += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        faces = out
    return [list(v) for v in verts], [i for f in faces for i in f]


def sphere_mesh(b, levels, material):
    pos, idx = icosphere(levels)
    ctype = 5123 if len(pos) < 65536 else 5125
    acc = (b.accessor(pos, "VEC3", 3, minmax=True), b.accessor(pos, "VEC3", 3),
           b.accessor(idx, "SCALAR", 1, ctype=ctype))
    return prim(acc, material)


MATERIALS = [
    {"name": "clay", "pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.35, 0.2, 1], "metallicFactor": 0,
                                               "roughnessFactor": 0.5}},
    {"name": "glass", "pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 1], "metallicFactor": 0,
                                                "roughnessFactor": 0},
     "extensions": {"KHR_materials_transmission": {"transmissionFactor": 1},
                    "KHR_materials_volume": {"thicknessFactor": 1, "attenuationDistance": 2,
                                             "attenuationColor": [0.6, 0.9, 0.7]}}},
    {"name": "floor", "pbrMetallicRoughness": {"baseColorFactor": [0.7, 0.7, 0.7, 1], "metallicFactor": 0}},
    {"name": "steel", "pbrMetallicRoughness": {"baseColorFactor": [0.9, 0.9, 0.9, 1], "metallicFactor": 1,
                                                "roughnessFactor": 0.05}},
]
EXTENSIONS = ["EXT_mesh_gpu_instancing", "KHR_lights_punctual", "KHR_materials_transmission",
              "KHR_materials_volume"]


def instances_scene():
    b = Builder()
    meshes = [{"name": "ball", "primitives": [sphere_mesh(b, 2, 0)]},
              {"name": "glass_box", "primitives": [prim(box(b), 1)]},
              {"name": "floor", "primitives": [prim(ground(b), 2)]},
              {"name": "steel_ball", "primitives": [sphere_mesh(b, 2, 3)]}]
    # The 16 EXT_mesh_gpu_instancing instances: a ring, each turned and scaled its own way.
    tr, ro, sc = [], [], []
    for k in range(16):
        a = 2 * math.pi * k / 16
        tr.append([3.2 * math.cos(a), 0.35 + 0.1 * (k % 3), 3.2 * math.sin(a)])
        ro.append(quat([0.3, 1, 0.2 * (k % 2)], 23.0 * k))
        sc.append([0.3 + 0.05 * (k % 4), 0.3, 0.3 - 0.03 * (k % 3)])
    gpu = {"attributes": {"TRANSLATION": b.accessor(tr, "VEC3", 3), "ROTATION": b.accessor(ro, "VEC4", 4),
                          "SCALE": b.accessor(sc, "VEC3", 3)}}
    nodes = [
        {"name": "floor", "mesh": 2},
        {"name": "rig", "translation": [0, 0.9, 0], "rotation": quat([0, 1, 0], 30), "scale": [1.2, 1.2, 1.2],
         "children": [2, 3]},
        {"name": "egg", "mesh": 0, "translation": [-1.2, 0, 0], "scale": [0.5, 0.8, 0.5],
         "rotation": quat([0, 0, 1], 25)},
        {"name": "steel", "mesh": 3, "translation": [1.1, -0.2, 0.2], "scale": [0.55, 0.55, 0.55]},
        {"name": "ring", "mesh": 0, "extensions": {"EXT_mesh_gpu_instancing": gpu}},
        {"name": "glass_near", "mesh": 1, "translation": [0.2, 0.62, 1.9], "rotation": quat([0, 1, 0], 40),
         "scale": [1.2, 1.2, 0.4]},
        {"name": "glass_far", "mesh": 1, "translation": [-0.6, 0.47, -1.5], "scale": [0.9, 0.9, 0.9]},
        {"name": "mirrored", "mesh": 0, "translation": [2.0, 1.8, -1.0], "scale": [-0.4, 0.4, 0.4]},
        {"name": "eye", "camera": 0, "translation": [0, 3.2, 7.5], "rotation": quat([1, 0, 0], -21)},
        {"name": "lamp", "translation": [2.5, 5, 3], "extensions": {"KHR_lights_punctual": {"light": 0}}},
    ]
    doc = {"scene": 0, "scenes": [{"nodes": [0, 1, 4, 5, 6, 7, 8, 9]}], "nodes": nodes, "meshes": meshes,
           "materials": MATERIALS, "extensionsUsed": EXTENSIONS,
           "cameras": [{"type": "perspective", "perspective": {"yfov": 0.7, "znear": 0.1, "aspectRatio": 1.5}}],
           "extensions": {"KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 60}]}}}
    return b.finish(doc)


def grid_scene(count, levels, moving):
    """`count` nodes on a square grid drawing one sphere; `moving`: each node's translation animates."""
    b = Builder()
    meshes = [{"name": "ball", "primitives": [sphere_mesh(b, levels, 0)]},
              {"name": "floor", "primitives": [prim(ground(b, size=float(count) ** 0.5 * 1.5), 2)]}]
    side = int(math.ceil(math.sqrt(count)))
    nodes = [{"name": "floor", "mesh": 1}]
    anims = []
    if moving:
        times = b.accessor([0.0, 1.0, 2.0], "SCALAR", 1, minmax=True)
    for k in range(count):
        x, z = (k % side - side / 2) * 2.2, (k // side - side / 2) * 2.2
        nodes.append({"mesh": 0, "translation": [x, 1.0, z]})
        if moving:
            keys = b.accessor([[x, 1.0, z], [x, 2.0 + (k % 7) * 0.2, z], [x, 1.0, z]], "VEC3", 3)
            anims.append((k + 1, keys))
    doc = {"scene": 0, "scenes": [{"nodes": list(range(len(nodes)))}], "nodes": nodes, "meshes": meshes,
           "materials": MATERIALS}
    if moving:
        doc["animations"] = [{"name": "bounce",
                              "samplers": [{"input": times, "output": keys} for _, keys in anims],
                              "channels": [{"sampler": i, "target": {"node": n, "path": "translation"}}
                                           for i, (n, _) in enumerate(anims)]}]
    return b.finish(doc)


def main():
    if len(sys.argv) == 3 and sys.argv[1] == "--bench":
        for name, doc in (("instances_4096.gltf", grid_scene(4096, 5, False)),
                          ("moving_10k.gltf", grid_scene(10000, 1, True))):
            with open(os.path.join(sys.argv[2], name), "w") as f:
                json.dump(doc, f)
        return
    if len(sys.argv) != 2:
        sys.exit("usage: make_instance_scenes.py OUT_DIR | --bench OUT_DIR")
    with open(os.path.join(sys.argv[1], "instances.gltf"), "w") as f:
        json.dump(instances_scene(), f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    main()
