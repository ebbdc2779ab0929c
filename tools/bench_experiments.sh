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
  ""
  "--workgroup 64x1"
  "--workgroup 32x2"
  "--workgroup 16x4"
  "--workgroup 8x1"
  "--workgroup 64x1 --order tile"
  "--workgroup 8x8 --order tile"
  "--no-specialize"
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
