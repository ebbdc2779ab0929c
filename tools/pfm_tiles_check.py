#!/usr/bin/env python3
"""Checks that rectangles of an image (PFM files written by `whitted render --region`) equal
the same pixels of the whole image, bit for bit.

Usage: tools/pfm_tiles_check.py WHOLE.pfm PART.pfm:X0:Y0 ...   (exit 1 on the first difference)
"""
import sys


def read_pfm(path):
    with open(path, "rb") as f:
        kind = f.readline().strip()
        w, h = map(int, f.readline().split())
        f.readline()  # scale (and byte order)
        return w, h, 3 if kind == b"PF" else 1, f.read()


def main():
    W, H, C, whole = read_pfm(sys.argv[1])
    for spec in sys.argv[2:]:
        path, x0, y0 = spec.rsplit(":", 2)
        x0, y0 = int(x0), int(y0)
        w, h, c, part = read_pfm(path)
        if c != C or x0 + w > W or y0 + h > H:
            sys.exit("%s: a %dx%d part at (%d, %d) does not fit the %dx%d image" % (path, w, h, x0, y0, W, H))
        row = 4 * c
        for y in range(h):  # PFM rows run bottom to top
            wy = H - 1 - (y0 + h - 1 - y)
            a = whole[(wy * W + x0) * row:(wy * W + x0 + w) * row]
            b = part[y * w * row:(y + 1) * w * row]
            if a != b:
                sys.exit("%s: row %d of the part differs from the whole image" % (path, h - 1 - y))
    print("every part equals the whole image bit for bit")


if __name__ == "__main__":
    main()
