#!/usr/bin/env bash
# The traversal experiments of docs/bench/optimizations.md: each configuration of the bench
# kernel on the same scenes, one line per (configuration, scene) appended to the benchmark log
# docs/bench/log.jsonl as the run RUN (default the date and time followed by -experiments), each
# with its configuration as "config" (tools/bench_log.py).
# The SPD scenes come from $WHITTED_SCENES (default ../shared/scenes beside the repository;
# tools/scenes-dir.sh).
# usage: tools/bench_experiments.sh [BUILD_DIR] [RUN] [bench args...]
set -uo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build-bench}"; run="${2:-$(date -u +%Y-%m-%dT%H%M)-experiments}"; shift $(( $# > 2 ? 2 : $# ))
source "$root/tools/scenes-dir.sh"
scene_root="$(scenes_dir "$root")" || exit 1
spd="$scene_root/spd"
scenes=("$spd/balls_s4.nff" "$spd/teapot_s12.nff")
configs=(
  ""
  "--workgroup 64x1"
  "--workgroup 32x2"
  "--workgroup 16x4"
  "--workgroup 8x1"
  "--workgroup 64x1 --order tile"
  "--workgroup 8x8 --order tile"
  "--no-specialize"
)
for c in "${configs[@]}"; do
  # shellcheck disable=SC2086
  python3 "$root/tools/bench_log.py" record --run "$run" --config "$c" -- \
    "$build/whitted" bench "${scenes[@]}" $c --no-embree --frame-runs 0 "$@" 2>/dev/null
  echo "done: $c" >&2
done
