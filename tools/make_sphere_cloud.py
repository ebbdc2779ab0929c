#!/usr/bin/env python3
"""A cloud of random spheres for the scaling benchmark (issue 28, tools/bench_spheres.sh).

N spheres with centres uniform in the unit cube and radius 0.6 / cbrt(N), so that the fraction of
the cube they fill, and what a fixed camera sees of them, is the same at every N: the frame time
then measures depth complexity, not a different picture. Written as NFF (`s` records after one
view, one light and one material) and/or binary little-endian PLY (float x, y, z, radius) with
the same spheres to the last bit: the PLY's floats are the NFF's decimals rounded once.

usage: tools/make_sphere_cloud.py N [--nff FILE] [--ply FILE] [--seed S]
"""
import argparse
import array
import os
import random
import sys

VIEW = """v
from 2.2 1.6 2.8
at 0.5 0.5 0.5
up 0 1 0
angle 40
hither 0.001
resolution 640 480
b 0.08 0.1 0.15
l 3 4 2
f 0.8 0.55 0.3 0.8 0.2 20 0 1
"""


def centres(n, seed):
    rng = random.Random(seed)
    r = rng.random
    for _ in range(n):
        # Six decimals: the NFF text is what both files hold.
        yield float("%.6f" % r()), float("%.6f" % r()), float("%.6f" % r())


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("count", type=int)
    ap.add_argument("--nff")
    ap.add_argument("--ply")
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    if a.count < 1 or not (a.nff or a.ply):
        sys.exit("make_sphere_cloud.py: give a positive count and --nff and/or --ply")
    radius = float("%.6g" % (0.6 / a.count ** (1.0 / 3.0)))
    chunk = 1 << 16
    nff = open(a.nff + ".tmp", "w") if a.nff else None
    ply = open(a.ply + ".tmp", "wb") if a.ply else None
    if nff:
        nff.write(VIEW)
    if ply:
        ply.write(("ply\nformat binary_little_endian 1.0\ncomment make_sphere_cloud.py seed %d\n"
                   "element vertex %d\nproperty float x\nproperty float y\nproperty float z\n"
                   "property float radius\nend_header\n" % (a.seed, a.count)).encode())
    rs = "%.6g" % radius
    lines, floats = [], array.array("f")
    for i, (x, y, z) in enumerate(centres(a.count, a.seed), 1):
        if nff:
            lines.append("s %.6f %.6f %.6f %s\n" % (x, y, z, rs))
        if ply:
            floats.extend((x, y, z, radius))
        if i % chunk == 0 or i == a.count:
            if nff:
                nff.write("".join(lines))
                lines.clear()
            if ply:
                if sys.byteorder != "little":
                    floats.byteswap()
                floats.tofile(ply)
                floats = array.array("f")
    for f, path in ((nff, a.nff), (ply, a.ply)):
        if f:
            f.close()
            os.replace(path + ".tmp", path)


if __name__ == "__main__":
    main()
