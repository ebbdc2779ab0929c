#!/usr/bin/env bash
# A camera given on the command line far from the origin (--from, --at at 1e6 and 3e6) renders
# the same depth as the same camera given in the scene file, within 1e-5 relative: both stay in
# double until the scene's origin is subtracted (issue 28; at 3e6 the eye used to move by up to
# 0.2 units, 7 % of the depth).
set -u
whitted="$1"; root="$2"
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
fail=0
for offset in 1000000.37 3000000.61; do
  python3 - "$offset" "$tmp/scene.json" <<'PY'
import json, sys
o = float(sys.argv[1])
def at(x, y, z): return [o + x, o * 0.5 + y, o * 0.25 + z]
scene = {
  "camera": {"from": at(0.3, 1.7, 6.1), "at": at(0.1, 0.4, -0.2), "fov": 40},
  "lights": [{"position": at(-3, 8, 4)}],
  "materials": {"m": {"class": "diffuse", "kd": [0.7, 0.6, 0.5]}},
  "objects": [
    {"type": "quad", "corner": at(-8, 0, 8), "edge1": [16, 0, 0], "edge2": [0, 0, -16], "material": "m"},
    {"type": "sphere", "center": at(-1.2, 1, 0), "radius": 1, "material": "m"},
    {"type": "box", "min": at(0.6, 0, -1), "max": at(2.2, 1.6, 0.6), "material": "m"}]}
json.dump(scene, open(sys.argv[2], "w"))
PY
  read -r from at < <(python3 -c "import json,sys; c=json.load(open('$tmp/scene.json'))['camera']; print(','.join(repr(v) for v in c['from']), ','.join(repr(v) for v in c['at']))")
  "$whitted" render "$tmp/scene.json" --width 80 --height 60 --depth "$tmp/file.pfm" --no-progress --validation || fail=1
  "$whitted" render "$tmp/scene.json" --width 80 --height 60 --depth "$tmp/cli.pfm" --from "$from" --at "$at" \
    --no-progress --validation || fail=1
  python3 - "$tmp/file.pfm" "$tmp/cli.pfm" "$offset" <<'PY' || fail=1
import math, struct, sys
def read(p):
    f = open(p, "rb"); f.readline(); w, h = map(int, f.readline().split()); f.readline()
    return struct.unpack("<%df" % (w * h), f.read(4 * w * h))
a, b = read(sys.argv[1]), read(sys.argv[2])
worst, hits = 0.0, 0
for x, y in zip(a, b):
    if math.isinf(x) or math.isinf(y):
        if math.isinf(x) != math.isinf(y):
            sys.exit("FAIL: at %s a pixel hits in one render and misses in the other" % sys.argv[3])
        continue
    hits += 1
    worst = max(worst, abs(x - y) / max(abs(x), 1e-30))
if hits == 0 or worst > 1e-5:
    sys.exit("FAIL: at %s the command-line camera's depth differs by %.3g relative (%d hits)" % (sys.argv[3], worst, hits))
print("camera at %s: --from/--at depth within %.2g relative of the file's camera (%d pixels hit)" % (sys.argv[3], worst, hits))
PY
done
exit "$fail"
