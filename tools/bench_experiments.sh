#!/usr/bin/env bash
# The traversal experiments of docs/bench/optimizations.md: each configuration of the bench
# kernel on the same scenes, one JSON line per (configuration, scene) into OUT.
# The SPD scenes come from $WHITTED_SCENES (default ../shared/scenes beside the repository;
# tools/scenes-dir.sh).
# usage: tools/bench_experiments.sh [BUILD_DIR] [OUT] [bench args...]
set -uo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build-bench}"; out="${2:-/tmp/bench_exp.jsonl}"; shift $(( $# > 2 ? 2 : $# ))
source "$root/tools/scenes-dir.sh"
scene_root="$(scenes_dir "$root")" || exit 1
spd="$scene_root/spd"
scenes=("$spd/balls_s4.nff" "$spd/teapot_s12.nff")
configs=(
  "--trace-kernel prod"
  "--trace-kernel exp"
  "--exp ordered=0"
  "--exp early-exit=0"
  "--exp stack=24"
  "--exp ssbo=1"
  "--trace-kernel prod --workgroup 64x1"
  "--trace-kernel prod --workgroup 32x2"
  "--trace-kernel prod --workgroup 16x4"
  "--trace-kernel prod --workgroup 8x1"
  "--trace-kernel prod --workgroup 64x1 --order tile"
  "--trace-kernel prod --workgroup 8x8 --order tile"
  "--trace-kernel prod --no-specialize"
)
: >"$out"
for c in "${configs[@]}"; do
  # shellcheck disable=SC2086
  "$build/whitted" bench "${scenes[@]}" $c --no-embree --frame-runs 0 --json - "$@" 2>/dev/null |
    python3 -c 'import json,sys
for l in sys.stdin:
  d=json.loads(l); d["config"]=sys.argv[1]; print(json.dumps(d))' "$c" >>"$out"
  echo "done: $c" >&2
done
