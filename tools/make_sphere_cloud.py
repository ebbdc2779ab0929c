#!/usr/bin/env python3
"""A cloud of random spheres for the scaling benchmark (issue 28, tools/bench_spheres.sh).

N spheres with centres uniform in the unit cube and radius 0.6 / cbrt(N), so that the fraction of
the cube they fill, and what a fixed camera sees of them, is the same at every N: the frame time
then measures depth complexity, not a different picture. Written as NFF (`s` records after one
view, one light and one material) and/or binary little-endian PLY (float x, y, z, radius) with
the same spheres to the last bit: the PLY's floats are the NFF's decimals rounded once.

With numpy (Debian's python3-numpy) the file is made array by array, about a minute for the
3.5x10^7-sphere NFF where the loop below took over an hour; the bytes are the same either way:
numpy's Mersenne Twister seeded with [S] is Python's random.Random(S), and the six decimals are
rounded exactly as "%.6f" rounds (see fixed6).

usage: tools/make_sphere_cloud.py N [--nff FILE] [--ply FILE] [--seed S] [--loop]
  --loop: the plain loop even where numpy is installed (tests/cli/sphere_cloud.sh compares them)
"""
import argparse
import array
import os
import random
import sys

try:
    import numpy as np
except ImportError:  # the loop below then writes the same bytes, slowly
    np = None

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


def fixed6(u):
    """Each of the doubles u (random() values: multiples of 2^-53 in [0, 1)) times 10^6, rounded
    to the nearest integer, ties to even, exactly: the digits "%.6f" % u writes. u * 10^6 =
    m * 15625 / 2^47 for the integer m = u * 2^53 (below 2^53), whose product with 15625 is
    split so that no term passes 64 bits."""
    m = (u * 2.0**53).astype(np.uint64)
    mh, ml = m >> np.uint64(24), m & np.uint64((1 << 24) - 1)
    a = mh * np.uint64(15625)  # below 2^43
    s = ((a & np.uint64((1 << 23) - 1)) << np.uint64(24)) + ml * np.uint64(15625)  # below 2^48
    q = (a >> np.uint64(23)) + (s >> np.uint64(47))
    rem = s & np.uint64((1 << 47) - 1)
    half = np.uint64(1 << 46)
    return q + ((rem > half) | ((rem == half) & ((q & np.uint64(1)) == np.uint64(1)))).astype(np.uint64)


def write_fast(count, seed, radius, rs, nff, ply):
    """The files of main()'s loop, a chunk of spheres at a time in numpy arrays."""
    rng = np.random.RandomState([seed])
    tail = (" " + rs + "\n").encode()
    width = 2 + 3 * 9 + len(tail) - 1  # "s " then three "d.dddddd " then the radius and newline
    chunk = 1 << 20
    for start in range(0, count, chunk):
        n = min(chunk, count - start)
        q = fixed6(rng.random_sample(3 * n)).reshape(n, 3)
        if ply:
            out = np.empty((n, 4), dtype="<f4")
            out[:, :3] = q.astype(np.float64) / 1e6  # the double nearest the decimals
            out[:, 3] = radius
            out.tofile(ply)
        if nff:
            line = np.empty((n, width), dtype=np.uint8)
            line[:, 0], line[:, 1] = ord("s"), ord(" ")
            for k in range(3):
                col = 2 + 9 * k
                whole, frac = q[:, k] // np.uint64(1000000), q[:, k] % np.uint64(1000000)
                line[:, col] = ord("0") + whole.astype(np.uint8)
                line[:, col + 1] = ord(".")
                for d in range(6):
                    line[:, col + 7 - d] = ord("0") + (frac % np.uint64(10)).astype(np.uint8)
                    frac //= np.uint64(10)
                if k < 2:
                    line[:, col + 8] = ord(" ")
            line[:, 2 + 9 * 2 + 8:] = np.frombuffer(tail, dtype=np.uint8)
            nff.write(line.tobytes())


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("count", type=int)
    ap.add_argument("--nff")
    ap.add_argument("--ply")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--loop", action="store_true", help="the plain loop, without numpy")
    a = ap.parse_args()
    if a.count < 1 or not (a.nff or a.ply):
        sys.exit("make_sphere_cloud.py: give a positive count and --nff and/or --ply")
    radius = float("%.6g" % (0.6 / a.count ** (1.0 / 3.0)))
    chunk = 1 << 16
    binary = np is not None and not a.loop
    nff = open(a.nff + ".tmp", "wb" if binary else "w") if a.nff else None
    ply = open(a.ply + ".tmp", "wb") if a.ply else None
    if nff:
        nff.write(VIEW.encode() if binary else VIEW)
    if ply:
        ply.write(("ply\nformat binary_little_endian 1.0\ncomment make_sphere_cloud.py seed %d\n"
                   "element vertex %d\nproperty float x\nproperty float y\nproperty float z\n"
                   "property float radius\nend_header\n" % (a.seed, a.count)).encode())
    rs = "%.6g" % radius
    if binary:
        write_fast(a.count, a.seed, radius, rs, nff, ply)
    lines, floats = [], array.array("f")
    for i, (x, y, z) in enumerate(centres(a.count, a.seed) if not binary else (), 1):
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
