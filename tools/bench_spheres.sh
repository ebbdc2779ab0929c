#!/usr/bin/env bash
# Scaling of whitted on clouds of random spheres (issue 28): for each count N, the cloud of
# tools/make_sphere_cloud.py (written once into DIR, as binary PLY and as NFF), loaded, built,
# uploaded and rendered at 640x480 through one fixed camera, one process per run. Prints one
# table row per file: load time and rate, BVH build, upload, the frame's GPU time, and the
# process's peak resident memory (/usr/bin/time: lavapipe's device memory is host memory, so
# it is counted too) in total and per sphere. The load average is taken before each run. Where
# both files of a count were rendered, their depth images are compared pixel by pixel.
#
# usage: tools/bench_spheres.sh [BUILD_DIR] [DIR] [N ...]   (default N: 1e5 1e6 1e7)
#   BUILD_THREADS=K passes --bvh-threads K (default: one per core); FORMATS="ply nff" (default
#   both). The clouds take 16 B (PLY) and 35 B (NFF) per sphere on disk. FORMATS=tri measures
#   the triangle half instead: N random triangles of tools/make_triangle_cloud.py (binary PLY,
#   49 B a triangle), with the same camera; its column "B/sphere" is then bytes a triangle.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build}"
dir="${2:-${TMPDIR:-/tmp}/whitted-clouds}"
shift $(($# > 2 ? 2 : $#))
counts=("$@")
[ ${#counts[@]} -gt 0 ] || counts=(100000 1000000 10000000)
formats="${FORMATS:-ply nff}"
mkdir -p "$dir"
camera=(--from 2.2,1.6,2.8 --at 0.5,0.5,0.5 --up 0,1,0 --fov 40)
# The cloud writers: a python3 with numpy where there is one (make_sphere_cloud.py is then
# fast: 17 s for the 3.5x10^7 NFF and PLY, against over an hour for its plain loop).
py=python3
for c in python3 /usr/bin/python3; do
  if "$c" -c 'import numpy' 2>/dev/null; then py="$c"; break; fi
done
threads=()
[ -n "${BUILD_THREADS:-}" ] && threads=(--bvh-threads "$BUILD_THREADS")

printf '| spheres | file | load ms | MB/s | build ms | upload ms | frame ms | peak MB | B/sphere | load avg |\n'
printf '|---|---|---|---|---|---|---|---|---|---|\n'
for n in "${counts[@]}"; do
  n=$(python3 -c "print(int(float('$n')))")
  for f in $formats; do
    file="$dir/cloud_$n.$f"
    [ "$f" = tri ] && file="$dir/tris_$n.ply"
    if [ ! -s "$file" ]; then
      if [ "$f" = tri ]; then "$py" "$root/tools/make_triangle_cloud.py" "$n" --ply "$file"
      else "$py" "$root/tools/make_sphere_cloud.py" "$n" "--$f" "$file"; fi
    fi
    load=$(cut -d' ' -f1 /proc/loadavg)
    out=$(/usr/bin/time -f 'peak_kb %M' "$build/whitted" render "$file" --width 640 --height 480 \
      "${camera[@]}" "${threads[@]}" --stats --no-progress -o "$dir/cloud_${n}_$f.png" --depth "$dir/cloud_${n}_$f.pfm" 2>&1) || {
      printf '| %s | %s | failed: %s |\n' "$n" "$f" "$(echo "$out" | grep -v '^peak_kb' | tail -1)"
      continue
    }
    python3 - "$n" "$f" "$file" "$load" <<EOF
import json, os, sys
n, fmt, path, load = int(sys.argv[1]), sys.argv[2], sys.argv[3], sys.argv[4]
out = """$out"""
stats = [json.loads(l) for l in out.splitlines() if l.startswith("{")][-1]
peak = [int(l.split()[1]) for l in out.splitlines() if l.startswith("peak_kb")][-1] * 1024
mb = os.path.getsize(path) / 1e6
print("| %d | %s | %.0f | %.0f | %.0f | %.0f | %.0f | %.0f | %.0f | %s |" % (
    n, fmt, stats["load_ms"], mb / (stats["load_ms"] / 1e3), stats["bvh_build_ms"],
    stats["upload_ms"], stats["render_ms"], peak / 1e6, peak / n, load))
EOF
  done
  if [[ " $formats " == *" ply "* && " $formats " == *" nff "* ]] &&
    [ -s "$dir/cloud_${n}_ply.pfm" ] && [ -s "$dir/cloud_${n}_nff.pfm" ]; then
    python3 - "$dir/cloud_${n}_ply.pfm" "$dir/cloud_${n}_nff.pfm" "$n" <<'PY'
import struct, sys
def pfm(path):
    with open(path, "rb") as f:
        kind = f.readline().strip()
        w, h = map(int, f.readline().split())
        scale = float(f.readline())
        data = f.read()
    n = w * h * (3 if kind == b"PF" else 1)
    return struct.unpack(("<" if scale < 0 else ">") + "%df" % n, data[: 4 * n])
a, b = pfm(sys.argv[1]), pfm(sys.argv[2])
same = sum(1 for x, y in zip(a, b) if x == y)
print("%s spheres: PLY and NFF depth equal on %d of %d pixels" % (sys.argv[3], same, len(a)))
PY
  fi
done
