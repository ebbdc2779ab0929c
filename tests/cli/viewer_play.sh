#!/usr/bin/env bash
# The viewer plays a moving scene (scenes/bouncing_balls.json) under a private Xvfb: it starts
# paused at --time 0.5 (the title shows the time), Right steps one frame (1/30 s) on and Left
# one back, Space plays (the time moves on) and pauses again, under the validation layer;
# then a frameless run plays too. tests/cli/xdrive.py drives the keys.
set -u
whitted="$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"; root="$2"
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
cat >"$tmp/drive.py" <<'PY'
import os, re, sys, time
sys.path.insert(0, os.environ["XDRIVE_DIR"])
from xdrive import *

def shown_time():
    m = re.search(r" t (-?[0-9.]+) s", title())
    return float(m.group(1)) if m else None

start(sys.argv[1:])
expect_title("t 0.50 s paused")
key("Right")
expect_title("t 0.53 s paused")
key("Left")
key("Left")
expect_title("t 0.47 s paused")
key("space")
for _ in range(300):  # playing: the time moves past where it was paused
    t = shown_time()
    if t is not None and t > 0.6 and "paused" not in title():
        break
    time.sleep(0.1)
else:
    sys.exit("FAIL: Space did not play; the title reads '%s'" % title())
key("space")
expect_title("paused")
sys.exit(finish())
PY
export XDRIVE_DIR="$root/tests/cli"
if ! "$root/tools/xvfb-run.sh" python3 "$tmp/drive.py" "$whitted" view "$root/scenes/bouncing_balls.json" \
    --width 160 --height 90 --paused --time 0.5 --validation >"$tmp/log" 2>&1; then
  echo "FAIL: the playback session failed:"; cat "$tmp/log"; exit 1
fi
# Frameless mode keeps updating while the balls move: 20 frames, each posed anew.
if ! "$root/tools/xvfb-run.sh" "$whitted" view "$root/scenes/bouncing_balls.json" --width 160 --height 90 \
    --frameless --accumulate --frames 20 --validation >"$tmp/log2" 2>&1; then
  echo "FAIL: frameless playback failed:"; cat "$tmp/log2"; exit 1
fi
poses="$(sed -n 's/.*, \([0-9]*\) poses,.*/\1/p' "$tmp/log2")"
if [ -z "$poses" ] || [ "$poses" -lt 19 ]; then echo "FAIL: frameless playback posed the scene ${poses:-no} times in 20 frames:"; cat "$tmp/log2"; exit 1; fi
echo "viewer playback: paused, stepped, played and paused by keys; frameless played 20 frames with $poses poses; no validation message"
