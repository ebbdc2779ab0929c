#!/usr/bin/env bash
# The figures of docs/instances.md (issue 27's two-level BVH), on a quiet machine:
#   1. a still scene through two levels (--instances on: its geometry under the identity
#      instance) against one level (--instances off), on bench's seven scenes: traversal
#      Mrays/s and the full frame, ROUNDS interleaved rounds, the median of each;
#   2. 4096 instances of a 20,480-triangle sphere rendered at 1280x720: peak host memory
#      (/usr/bin/time) with two levels, and what flattening it does;
#   3. 10,000 moving instances: the per-frame top-level refit, compileGeometry and upload
#      (`render --time-range --stats`), median over 20 frames.
# The scenes of 2 and 3 are written by tools/make_instance_scenes.py --bench; the SPD and glTF
# scenes come from $WHITTED_SCENES (default ../shared/scenes; tools/scenes-dir.sh).
# usage: tools/bench_instances.sh [BUILD_DIR] [ROUNDS]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build}"; rounds="${2:-3}"
whitted="$build/whitted"
source "$root/tools/scenes-dir.sh"
scenes="$(scenes_dir "$root")"
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
list=("$root/scenes/default.json" "$scenes/spd/balls_s4.nff" "$scenes/spd/gears_s4.nff" "$scenes/spd/teapot_s12.nff"
      "$scenes/spd/tetra_s6.nff" "$scenes/gltf/DamagedHelmet/glTF-Binary/DamagedHelmet.glb"
      "$scenes/gltf/Sponza/Sponza.gltf")
for r in $(seq 1 "$rounds"); do
  for s in "${list[@]}"; do
    for mode in off on; do
      "$whitted" bench "$s" --no-embree --width 640 --height 360 --runs 3 --frame-runs 1 --instances "$mode" \
        --json - 2>/dev/null | sed "s/^{/{\"mode\":\"$mode\",\"round\":$r,/" >> "$tmp/still.jsonl"
    done
  done
done
python3 - "$tmp/still.jsonl" <<'PY'
import json, statistics, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
print("%-20s %12s %12s %8s %12s %12s %8s" % ("scene", "frame off", "frame on", "on/off",
                                           "primary off", "primary on", "on/off"))
ratios = []
for scene in dict.fromkeys(r["scene"] for r in rows):
    med = lambda mode, key: statistics.median(r[key] for r in rows if r["scene"] == scene and r["mode"] == mode)
    f0, f1 = med("off", "frame_ms"), med("on", "frame_ms")
    p0, p1 = med("off", "primary_mrays"), med("on", "primary_mrays")
    ratios.append(f1 / f0)
    print("%-20s %9.1f ms %9.1f ms %8.3f %8.2f Mr/s %8.2f Mr/s %8.3f" % (scene, f0, f1, f1 / f0, p0, p1, p1 / p0))
print("frame time on/off: median %.3f, worst %.3f" % (statistics.median(ratios), max(ratios)))
PY
echo "load average after the still scenes: $(cut -d' ' -f1-3 /proc/loadavg)"

python3 "$root/tools/make_instance_scenes.py" --bench "$tmp"
/usr/bin/time -f "4096 instances, two levels: peak host memory %M KB, wall %e s" \
  "$whitted" render "$tmp/instances_4096.gltf" --width 1280 --height 720 -o "$tmp/i.png" --no-progress --stats \
  2>&1 | grep -o '"levels":"[^"]*"\|"render_ms":[0-9.]*\|peak host memory.*' || true
/usr/bin/time -f "4096 instances, flattened: peak host memory %M KB, wall %e s" \
  "$whitted" render "$tmp/instances_4096.gltf" --instances off --width 1280 --height 720 -o "$tmp/f.png" \
  --no-progress 2>&1 | tail -2 || true
"$whitted" render "$tmp/moving_10k.gltf" --time-range 0:2 --fps 10 --width 64 --height 36 -o "$tmp/m_%02d.png" \
  --stats --no-progress 2>&1 | python3 -c '
import json, statistics, sys
frames = [json.loads(l) for l in sys.stdin if l.startswith("{")][1:]  # frame 0 builds everything
med = lambda k: statistics.median(f[k] for f in frames)
print("10,000 moving instances, median of %d frames: top refit %.2f ms, compileGeometry %.2f ms, upload %.2f ms, "
      "whole pose (glTF pose included) %.2f ms" % (len(frames), med("top_build_ms"), med("bvh_build_ms"),
                                                   med("upload_ms"), med("pose_ms")))'
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
