#!/usr/bin/env bash
# Issue 29's "budget spent well", on scenes the quality ladder was not read from (the ladder
# came from glass, soft_shadows, balls_s1, BoxTextured and tradeoff_ambient: docs/quality.md).
# For each scene `whitted tradeoff --budgets auto` sweeps the knobs against a reference, then
# renders what `render --budget-ms T` chooses for budgets from 1.25x the sweep's cheapest
# point, doubling, to 4x the paper default's time, timed like the sweep's points: its time
# against T ("kept": at most 1.25 T) and its RMSE against the best RMSE of the sweep within T
# ("spent well": at most 1.25x). Prints the tables (tools/tradeoff_plot.py --markdown), draws
# each scene's plot with the choices on it, and a summary line.
# The SPD and glTF scenes come from $WHITTED_SCENES (default ../shared/scenes;
# tools/scenes-dir.sh). The cost models are cached as for any --budget-ms render
# ($WHITTED_CACHE/cost): a model measured on a loaded machine stays; set WHITTED_CACHE to a
# fresh folder for figures of this machine now.
# usage: tools/budget_spent.sh [BUILD_DIR] [OUT_DIR] [WIDTH HEIGHT]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build}"; out="${2:-$root/tradeoff-budget}"; width="${3:-160}"; height="${4:-120}"
source "$root/tools/scenes-dir.sh"
scenes="$(scenes_dir "$root")"
# From the repository root, with the scenes' paths relative to it where they can be, so that the
# tables name no folder of this machine.
cd "$root"
case "${WHITTED_SCENES:-../shared/scenes}" in /*) ;; *) scenes="${WHITTED_SCENES:-../shared/scenes}" ;; esac
list=("scenes/default.json" "scenes/cornell.json" "scenes/deep_glass.json"
      "$scenes/spd/gears_s4.nff" "$scenes/spd/teapot_s12.nff" "$scenes/spd/tetra_s6.nff"
      "$scenes/gltf/DamagedHelmet/glTF-Binary/DamagedHelmet.glb" "$scenes/gltf/Sponza/Sponza.gltf")
mkdir -p "$out"
for s in "${list[@]}"; do
  echo "$(basename "$s"): load average before $(cut -d' ' -f1-3 /proc/loadavg)"
  # A reference of 64 samples a pixel with 32 shadow and 32 sky rays a hit (4x the samples of
  # the committed study's), and its seed check.
  "$build/whitted" tradeoff "$s" --width "$width" --height "$height" --runs 3 --ref-spp 64 \
    --ref-light-samples 32 --ref-ambient-samples 32 --ref-min-weight 0.001 --budgets auto --out "$out"
  echo "$(basename "$s"): load average after $(cut -d' ' -f1-3 /proc/loadavg)"
done
tables=()
for s in "${list[@]}"; do
  stem="$(basename "$s")"; tables+=("$out/${stem%.*}.json")
done
"${PYTHON:-python3}" "$root/tools/tradeoff_plot.py" --markdown "${tables[@]}"
"${PYTHON:-python3}" "$root/tools/tradeoff_plot.py" "${tables[@]}"
"${PYTHON:-python3}" - "${tables[@]}" <<'EOF'
import json, sys
kept = well = n = 0
worst = []
for t in sys.argv[1:]:
    d = json.load(open(t))
    for b in d.get("budgets", []):
        n += 1
        kept += b["kept"]
        r = b.get("ratio") or -1
        well += 0 < r <= 1.25
        worst.append((r, d["stem"], b["budget_ms"]))
worst.sort(reverse=True)
print("budgets kept (actual <= 1.25 T): %d of %d; spent well (RMSE <= 1.25x the sweep's best within T): %d of %d"
      % (kept, n, well, n))
print("largest RMSE ratios: " + ", ".join("%s %.1f ms %.2f" % (s, b, r) for r, s, b in worst[:5]))
EOF
