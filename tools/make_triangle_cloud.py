#!/usr/bin/env python3
"""A soup of random triangles for the scaling benchmark's triangle half (issue 28,
tools/bench_spheres.sh with FORMATS=tri).

N triangles whose centres are uniform in the unit cube, each corner within 1.2 / cbrt(N) of its
centre along every axis, so that, as with tools/make_sphere_cloud.py's spheres, the cube is
filled alike at every N and a fixed camera sees the same picture: the frame time measures depth
complexity. Written as binary little-endian PLY: 3N vertices (float x, y, z) and N faces (uchar
3, int a, b, c), each triangle its own three vertices (a soup, as a simulation's or a mesher's
output before welding), with one view line in a comment for reference.

usage: tools/make_triangle_cloud.py N --ply FILE [--seed S]
"""
import argparse
import array
import os
import random
import sys


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("count", type=int)
    ap.add_argument("--ply", required=True)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    if a.count < 1:
        sys.exit("make_triangle_cloud.py: give a positive count")
    size = 1.2 / a.count ** (1.0 / 3.0)
    rng = random.Random(a.seed)
    r = rng.random
    chunk = 1 << 16
    with open(a.ply + ".tmp", "wb") as f:
        f.write(("ply\nformat binary_little_endian 1.0\ncomment make_triangle_cloud.py seed %d\n"
                 "element vertex %d\nproperty float x\nproperty float y\nproperty float z\n"
                 "element face %d\nproperty list uchar int vertex_indices\nend_header\n"
                 % (a.seed, 3 * a.count, a.count)).encode())
        # The vertices, chunk by chunk.
        done = 0
        while done < a.count:
            n = min(chunk, a.count - done)
            v = array.array("f")
            for _ in range(n):
                cx, cy, cz = r(), r(), r()
                for _ in range(3):
                    v.extend((cx + size * (r() - 0.5), cy + size * (r() - 0.5), cz + size * (r() - 0.5)))
            if sys.byteorder != "little":
                v.byteswap()
            v.tofile(f)
            done += n
        # The faces: 3 then three little-endian int32 indices.
        done = 0
        while done < a.count:
            n = min(chunk, a.count - done)
            out = bytearray()
            for t in range(done, done + n):
                out += b"\x03" + (3 * t).to_bytes(4, "little") + (3 * t + 1).to_bytes(4, "little") + \
                    (3 * t + 2).to_bytes(4, "little")
            f.write(out)
            done += n
    os.replace(a.ply + ".tmp", a.ply)


if __name__ == "__main__":
    main()
