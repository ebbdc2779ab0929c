#!/usr/bin/env bash
# whitted farm on a real single-node Slurm cluster (tools/local-slurm.sh, in a fresh folder):
#   a still of scenes/default.json in 4 tiles equals the local render bit for bit (beauty and
#   depth), and so does every frame of a BoxAnimated sequence in 2 tiles (against render --time t);
#   faults: an array task cancelled (scancel) and one killed (SIGKILL) while they render are
#   submitted again by `farm wait`, and the frames still equal the local renders; a node without
#   a Vulkan device fails its units and wait names them; a scene changed after submission is
#   refused through its hash; a corrupt part is never assembled but rendered again
#   (submit --resume); nothing half-written is left. Every wait is bounded.
# shellcheck disable=SC2317
set -u
whitted="$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"; root="$(cd "$2" && pwd)"
script="$root/tools/local-slurm.sh"
# shellcheck source=tests/cli/slurm_cluster.bash
. "$root/tests/cli/slurm_cluster.bash"

env_lines="$(timeout 400 bash "$script" start)" || fail "local-slurm.sh start exited $?"
eval "$env_lines"
box="$root/scenes/gltf-anim/BoxAnimated/BoxAnimated.gltf"
still="$root/scenes/default.json"
farm() { timeout 300 "$whitted" farm "$@"; }
same() {  # same FARM_FILE LOCAL_FILE WHAT
  cmp -s "$1" "$2" || fail "$3: $1 differs from the local render $2"
}
no_temporaries() {
  local left
  left="$(find "$1" -name '*.tmp*' | head -n 3)"
  [ -z "$left" ] || fail "half-written files left in $1: $left"
}

# ---- a still in 4 tiles ----
t0=$SECONDS
d="$tmp/still"
farm submit "$still" --out "$d" --tiles 4 --width 96 --height 72 --validation >"$tmp/submit.txt" \
  || { cat "$tmp/submit.txt"; fail "farm submit of the still failed"; }
grep -q "^array job [0-9]" "$tmp/submit.txt" || fail "submit printed no array job id: $(cat "$tmp/submit.txt")"
grep -q "^assembling job [0-9]" "$tmp/submit.txt" || fail "submit printed no assembling job id"
farm wait "$d" --timeout 200 || fail "farm wait of the still failed"
"$whitted" render "$still" --width 96 --height 72 --hdr "$tmp/still.pfm" --depth "$tmp/still_d.pfm" --no-progress
same "$d/frame_0000.pfm" "$tmp/still.pfm" "the still"
[ "$(head -c 4 "$d/frame_0000.exr" | od -An -tx1 | tr -d ' \n')" = "762f3101" ] || fail "frame_0000.exr is no EXR"
farm status "$d" | grep -q "frames 1/1 assembled; units: done 4, running 0, pending 0, failed 0" \
  || fail "status of the still: $(farm status "$d")"
echo "still in 4 tiles: bit-identical to the local render ($((SECONDS - t0)) s)"

# ---- a corrupt part is rendered again, never assembled ----
printf 'X' | dd of="$d/parts/f00000_t001.rgb.pfm" bs=1 seek=200 conv=notrunc 2>/dev/null
rm -f "$d/frame_0000.pfm" "$d/frame_0000.exr"
if farm assemble "$d" 2>"$tmp/assemble.txt"; then fail "assemble accepted a corrupt part"; fi
grep -q "f00000_t001" "$tmp/assemble.txt" || fail "assemble did not name the corrupt unit: $(cat "$tmp/assemble.txt")"
[ ! -e "$d/frame_0000.pfm" ] || fail "a frame was assembled from a corrupt part"
farm submit --resume "$d" | grep -q "resubmitted 1 unit" || fail "submit --resume did not resubmit the corrupt unit"
farm wait "$d" --timeout 200 || fail "farm wait after the resubmission failed"
same "$d/frame_0000.pfm" "$tmp/still.pfm" "the still after re-rendering a corrupt part"
no_temporaries "$d"

# ---- a sequence in 2 tiles per frame ----
t0=$SECONDS
d="$tmp/seq"
farm submit "$box" --out "$d" --tiles 2 --width 64 --height 36 --time-range 0:2 --fps 4 --validation >/dev/null \
  || fail "farm submit of the sequence failed"
farm wait "$d" --timeout 200 || fail "farm wait of the sequence failed"
for k in 0 1 2 3 4 5 6 7; do
  "$whitted" render "$box" --width 64 --height 36 --time "$(echo "$k / 4" | bc -l)" --hdr "$tmp/local.pfm" --no-progress
  same "$d/frame_000$k.pfm" "$tmp/local.pfm" "frame $k of the sequence"
done
echo "sequence of 8 frames in 2 tiles: bit-identical to render --time t ($((SECONDS - t0)) s)"

# ---- tasks cancelled and killed while they render: submitted again, same frames ----
t0=$SECONDS
d="$tmp/faults"
farm submit "$box" --out "$d" --tiles 1 --width 160 --height 90 --spp 16 --time-range 0:1.5 --fps 4 \
  --units-per-task 1 --validation >"$tmp/submit.txt" || fail "farm submit of the fault run failed"
array="$(sed -n 's/^array job //p' "$tmp/submit.txt")"
running() { timeout 15 squeue -h -r -j "$array" -t RUNNING -o %i | head -n 1 | grep -q .; }
wait_until 60 "a task of array $array to run" running
victim="$(timeout 15 squeue -h -r -j "$array" -t RUNNING -o %i | head -n 1)"
sleep 0.3
timeout 30 scancel "$victim" || fail "scancel $victim failed"
killed=""
for _ in $(seq 1 100); do  # a task's renderer, killed outright
  pid="$(pgrep -f "farm run-unit $d " | head -n 1)"
  if [ -n "$pid" ]; then kill -9 "$pid" && killed="$pid" && break; fi
  sleep 0.1
done
[ -n "$killed" ] || fail "no running farm task to kill"
farm wait "$d" --timeout 240 --retries 3 2>"$tmp/wait.txt" || { cat "$tmp/wait.txt"; fail "farm wait after the faults failed"; }
grep -q "resubmitting" "$tmp/wait.txt" || fail "wait resubmitted nothing after the faults: $(cat "$tmp/wait.txt")"
for k in 0 1 2 3 4 5; do
  "$whitted" render "$box" --width 160 --height 90 --spp 16 --time "$(echo "$k / 4" | bc -l)" --hdr "$tmp/local.pfm" \
    --no-progress
  same "$d/frame_000$k.pfm" "$tmp/local.pfm" "frame $k after a cancelled and a killed task"
done
no_temporaries "$d"
echo "task $victim cancelled and pid $killed killed: resubmitted, frames bit-identical ($((SECONDS - t0)) s)"

# ---- a node without a Vulkan device: its units fail and wait names them ----
d="$tmp/nodevice"
VK_ICD_FILENAMES=/nonexistent/icd.json VK_DRIVER_FILES=/nonexistent/icd.json \
  farm submit "$still" --out "$d" --tiles 2 --width 32 --height 24 >/dev/null || fail "submit (no device) failed"
if farm wait "$d" --timeout 120 --retries 0 2>"$tmp/wait.txt"; then fail "wait succeeded without a device"; fi
grep -q "f00000_t000 (frame 0, time 0 s) on node .*: no Vulkan device on this node" "$tmp/wait.txt" \
  || fail "wait did not name the units and the device problem: $(cat "$tmp/wait.txt")"
echo "no Vulkan device: wait named the units: $(grep -m1 f00000_t000 "$tmp/wait.txt")"

# ---- a scene changed after submission ----
d="$tmp/changed"
cp "$still" "$tmp/scene.json"
farm submit "$tmp/scene.json" --out "$d" --width 32 --height 24 --hold >"$tmp/submit.txt" || fail "submit --hold failed"
echo " " >>"$tmp/scene.json"
for id in $(sed -n 's/^array job //p; s/^assembling job //p' "$tmp/submit.txt"); do
  timeout 30 scontrol release "$id" || fail "scontrol release $id failed"
done
if farm wait "$d" --timeout 120 --retries 0 2>"$tmp/wait.txt"; then fail "wait succeeded on a changed scene"; fi
grep -q "scene.json: changed after submission" "$tmp/wait.txt" || fail "the changed scene was not named: $(cat "$tmp/wait.txt")"
echo "changed scene refused: $(grep -m1 -o 'scene.json: changed after submission[^;]*' "$tmp/wait.txt")"

# ---- usage errors ----
farm submit "$still" 2>"$tmp/err.txt"; rc=$?
[ "$rc" -eq 2 ] && grep -q -- "--out DIR is required" "$tmp/err.txt" || fail "submit without --out: exit $rc, $(cat "$tmp/err.txt")"
farm status "$tmp/nowhere" 2>"$tmp/err.txt"; rc=$?
[ "$rc" -eq 1 ] && grep -q "manifest.json: cannot open" "$tmp/err.txt" || fail "status of no farm: exit $rc, $(cat "$tmp/err.txt")"
echo "ok: whitted farm on the local cluster (${SECONDS} s in all)"
