#!/usr/bin/env bash
# Runs `whitted bench` over the benchmark suite of docs/bench/results.md (1280x720) and appends
# the run, one line per scene, to the benchmark log docs/bench/log.jsonl under the name RUN
# (default the date and time; tools/bench_log.py). Extra arguments go to the bench. On the
# 2-core machine of the report each full Whitted frame takes seconds to a minute on lavapipe,
# so the suite times 3 trace runs after 1 warm-up and ONE full frame without
# warm-up per scene (the bench's defaults are 5 runs and 5 frames; pass --runs/--frame-runs).
# The SPD and glTF scenes come from $WHITTED_SCENES (default ../shared/scenes beside the
# repository; tools/scenes-dir.sh).
# usage: tools/bench_run.sh [BUILD_DIR] [RUN] [bench args...]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build-bench}"; run="${2:-$(date -u +%Y-%m-%dT%H%M)}"; shift $(( $# > 2 ? 2 : $# ))
source "$root/tools/scenes-dir.sh"
scene_root="$(scenes_dir "$root")"
spd="$scene_root/spd"; gltf="$scene_root/gltf"
python3 "$root/tools/bench_log.py" record --run "$run" -- "$build/whitted" bench "$root/scenes/default.json" \
  "$spd/balls_s4.nff" "$spd/gears_s4.nff" "$spd/mount_s6.nff" "$spd/rings_s7.nff" \
  "$spd/teapot_s12.nff" "$spd/tetra_s6.nff" "$spd/tree_s11.nff" \
  "$gltf/CornellBox/cornellBox.gltf" "$gltf/DamagedHelmet/glTF-Binary/DamagedHelmet.glb" \
  "$gltf/Sponza/Sponza.gltf" "$gltf/MetalRoughSpheresNoTextures/glTF-Binary/MetalRoughSpheresNoTextures.glb" \
  --width 1280 --height 720 --runs 3 --warmup 1 --frame-runs 1 --frame-warmup 0 "$@"
