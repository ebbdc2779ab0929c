"""8-bit PNG images for the viewer's tests (python3, no extra packages): `python3
pngdiff.py A.png B.png MAX MEAN` compares two images of the same size channel by channel and
exits 1, saying so, when the largest difference exceeds MAX or the mean exceeds MEAN; `import
pngdiff` gives read_png."""
import struct, sys, zlib


def read_png(path):
    """8-bit RGB/RGBA/grey non-interlaced PNG -> (width, height, channels, bytes)."""
    data = open(path, "rb").read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        sys.exit(f"FAIL: {path} is not a PNG")
    pos, idat = 8, b""
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        pos += 12 + length
        if kind == b"IHDR":
            width, height, depth, colour, _, _, interlace = struct.unpack(">IIBBBBB", body)
            if depth != 8 or interlace != 0 or colour not in (0, 2, 6):
                sys.exit(f"FAIL: {path}: unsupported PNG (depth {depth}, colour {colour})")
        elif kind == b"IDAT":
            idat += body
    channels = {0: 1, 2: 3, 6: 4}[colour]
    raw, stride = zlib.decompress(idat), width * channels
    out, prev, k = bytearray(), bytearray(stride), 0
    for _ in range(height):
        kind, line = raw[k], bytearray(raw[k + 1:k + 1 + stride])
        k += 1 + stride
        for x in range(stride):
            a = line[x - channels] if x >= channels else 0
            b = prev[x]
            c = prev[x - channels] if x >= channels else 0
            if kind == 1: line[x] = (line[x] + a) & 255
            elif kind == 2: line[x] = (line[x] + b) & 255
            elif kind == 3: line[x] = (line[x] + (a + b) // 2) & 255
            elif kind == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[x] = (line[x] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        out += line
        prev = line
    return width, height, channels, bytes(out)


def compare(a_path, b_path, max_allowed, mean_allowed, what):
    a, b = read_png(a_path), read_png(b_path)
    if a[:3] != b[:3]:
        sys.exit(f"FAIL: {what}: {a[:3]} vs {b[:3]} (width, height, channels)")
    diff = [abs(p - q) for p, q in zip(a[3], b[3])]
    worst, mean = max(diff), sum(diff) / len(diff)
    if worst > max_allowed or mean > mean_allowed:
        sys.exit(f"FAIL: {what}: max channel difference {worst}, mean {mean:.5f} "
                 f"(allowed {max_allowed}, {mean_allowed})")
    print(f"{what}: {a[0]}x{a[1]}, max channel difference {worst}, mean {mean:.5f}")


if __name__ == "__main__":
    compare(sys.argv[1], sys.argv[2], int(sys.argv[3]), float(sys.argv[4]), sys.argv[5])
