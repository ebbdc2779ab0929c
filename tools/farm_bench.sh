#!/usr/bin/env bash
# The farm's overhead against one local process (docs/farm.md): renders the same frames both
# ways, interleaved ROUNDS times, on the cluster SLURM_CONF points at (tools/local-slurm.sh):
#   local   whitted render SCENE --time-range ... --exr/--hdr per frame (the farm's outputs)
#   farm    whitted farm submit ... --tiles T, then farm wait (submission to the last frame)
#   slurm   Slurm's own latency for the same shape of work: a job array of as many tasks doing
#           nothing, and a job after it (afterok), from submission to the end of the last
# and prints each figure, the load average beside it, and overhead = farm - local - slurm.
#   tools/farm_bench.sh [ROUNDS] [-- FARM/RENDER OPTIONS]   (defaults: 3 rounds, BoxAnimated
#   at 640x360, 48 frames at 24 fps, 2 tiles)
set -euo pipefail
cd "$(dirname "$0")/.."
rounds="${1:-3}"
whitted="${WHITTED:-build/whitted}"
scene="${FARM_BENCH_SCENE:-scenes/gltf-anim/BoxAnimated/BoxAnimated.gltf}"
tiles="${FARM_BENCH_TILES:-2}"
args=(--width 640 --height 360 --time-range 0:2 --fps 24)
[ -n "${SLURM_CONF:-}" ] || { echo "farm_bench: SLURM_CONF is not set (eval \"\$(tools/local-slurm.sh start)\")" >&2; exit 1; }
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
now() { date +%s.%N; }
load() { cut -d' ' -f1 /proc/loadavg; }
tasks="$(sinfo -h -o %C | awk -F/ '{print $4}')"
"$whitted" render "$scene" "${args[@]}" --hdr "$tmp/warm_%04d.pfm" --no-progress  # kernels compiled, files cached
for r in $(seq 1 "$rounds"); do
  rm -rf "$tmp/local" "$tmp/farm"; mkdir -p "$tmp/local"
  l0="$(load)"; t0="$(now)"
  "$whitted" render "$scene" "${args[@]}" --exr "$tmp/local/frame_%04d.exr" --hdr "$tmp/local/frame_%04d.pfm" --no-progress
  t1="$(now)"
  "$whitted" farm submit "$scene" --out "$tmp/farm" --tiles "$tiles" "${args[@]}" >/dev/null
  "$whitted" farm wait "$tmp/farm" >/dev/null
  t2="$(now)"
  # Slurm alone: the same number of tasks doing nothing, then a dependent job.
  a="$(sbatch --parsable --array=0-$((tasks - 1)) -o /dev/null --wrap true)"; a="${a%%;*}"
  b="$(sbatch --parsable --dependency=afterok:"$a" -o /dev/null --wrap true)"; b="${b%%;*}"
  while [ -n "$(squeue -h -j "$a,$b" -o %i 2>/dev/null)" ]; do sleep 0.1; done
  t3="$(now)"
  for f in "$tmp"/local/frame_*.pfm; do cmp -s "$f" "$tmp/farm/$(basename "$f")" || { echo "farm_bench: $(basename "$f") differs" >&2; exit 1; }; done
  awk -v l="$(echo "$t1 - $t0" | bc)" -v f="$(echo "$t2 - $t1" | bc)" -v s="$(echo "$t3 - $t2" | bc)" -v r="$r" \
      -v la="$l0" -v lb="$(load)" -v n="$tasks" \
    'BEGIN { printf "round %d: local %.2f s, farm %.2f s, slurm alone (%d tasks + afterok) %.2f s, overhead farm - local - slurm %.2f s = %.0f %% of local (load %s -> %s)\n", r, l, f, n, s, f - l - s, 100 * (f - l - s) / l, la, lb }'
done
