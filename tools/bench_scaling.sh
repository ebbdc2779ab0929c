#!/usr/bin/env bash
# Scaling sweep of docs/bench/scaling.{png,svg}: SPD databases at growing size factors (and the
# 1M-triangle glTF model), traced at 320x180 with 3 timed runs, no full frame. The scenes come
# from $WHITTED_SCENES (default ../shared/scenes beside the repository; tools/scenes-dir.sh).
# The run goes to the benchmark log docs/bench/log.jsonl under the name RUN (default the date and
# time followed by -scaling; tools/bench_log.py).
# usage: tools/bench_scaling.sh [BUILD_DIR] [RUN] [bench args...]; then
#        tools/bench_plot.py RUN docs/bench/scaling.svg
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build-bench}"; run="${2:-$(date -u +%Y-%m-%dT%H%M)-scaling}"; shift $(( $# > 2 ? 2 : $# ))
source "$root/tools/scenes-dir.sh"
scene_root="$(scenes_dir "$root")"
spd="$scene_root/spd"
python3 "$root/tools/bench_log.py" record --run "$run" -- "$build/whitted" bench \
  "$spd/tetra_s1.nff" "$spd/tetra_s5.nff" "$spd/tetra_s6.nff" "$spd/large/tetra_s8.nff" \
  "$spd/teapot_s2.nff" "$spd/teapot_s4.nff" "$spd/teapot_s12.nff" "$spd/large/teapot_s24.nff" \
  "$spd/mount_s5.nff" "$spd/mount_s6.nff" "$spd/large/mount_s8.nff" \
  "$spd/balls_s1.nff" "$spd/balls_s3.nff" "$spd/balls_s4.nff" "$spd/large/balls_s5.nff" \
  "$spd/large/balls_s6.nff" \
  "$scene_root/gltf/MetalRoughSpheresNoTextures/glTF-Binary/MetalRoughSpheresNoTextures.glb" \
  --width 320 --height 180 --runs 3 --frame-runs 0 --no-packets "$@"
