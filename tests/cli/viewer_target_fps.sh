#!/usr/bin/env bash
# `view --target-fps F --orbit DEG_PER_S --frames N` under a private Xvfb: the scripted orbit
# moves the camera every frame, so every frame after the first is a moving frame rendered at a
# rung of the quality ladder (docs/quality.md); the viewer prints the rungs it predicted and the
# frames it rendered at each, and the validation layer stays quiet. Not a timing test: the
# frame rate is printed, not compared with a bound.
set -u
whitted="$1"; root="$2"
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
export WHITTED_CACHE="$tmp/cache"
if ! "$root/tools/xvfb-run.sh" "$whitted" view "$root/scenes/default.json" --width 64 --height 48 --validation \
    --vsync off --frames 12 --target-fps 20 --orbit 45 >"$tmp/out" 2>"$tmp/err"; then
  echo "FAIL: whitted view --target-fps --orbit exited non-zero:"; cat "$tmp/out" "$tmp/err"; exit 1
fi
fail=0
grep -Eq "rungs predicted \(.* pilot renders\): (preview|draft)[a-z0-9., ]* [0-9.]* ms" "$tmp/err" ||
  { echo "FAIL: no prediction of the rungs on stderr:"; cat "$tmp/err"; fail=1; }
used="$(sed -n 's/^whitted view: target 20 fps: moving frames by rung: //p' "$tmp/out")"
python3 - "$used" <<'PY' || fail=1
import re, sys
counts = [int(n) for n in re.findall(r": (\d+) frames", sys.argv[1])]
if sum(counts) != 11:  # every frame but the first (the one before the first move is counted still)
    print("FAIL: moving frames by rung: '%s' (want 11 in all)" % sys.argv[1]); sys.exit(1)
PY
grep -q "12 frames at 64x48" "$tmp/out" || { echo "FAIL: no frame-rate line:"; cat "$tmp/out"; fail=1; }
if [ "$fail" -ne 0 ]; then exit 1; fi
echo "viewer --target-fps --orbit: $used"
