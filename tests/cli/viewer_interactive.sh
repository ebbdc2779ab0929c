#!/usr/bin/env bash
# Drives the interactive viewer under a private Xvfb through XTest (python3 + ctypes, no extra
# packages): every knob key, orbit/look drags, scroll, fly keys, F and R, frameless on and off,
# resolution scale down and up, a window resize (swapchain recreation), a screenshot with P
# after the resize, then Esc. Runs under the validation layer: any message fails the viewer
# (VIEWER_TEST_VALIDATION=--sync-validation runs it under synchronisation validation).
set -u
whitted="$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"; root="$2"
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
if [ ! -e /usr/lib/x86_64-linux-gnu/libXtst.so.6 ] && ! ldconfig -p 2>/dev/null | grep -q libXtst.so.6; then
  echo "FAIL: libXtst.so.6 is missing (apt-get install libxtst6)"; exit 1
fi
cat >"$tmp/drive.py" <<'PY'
import os, sys
sys.path.insert(0, os.environ["XDRIVE_DIR"])
import xdrive
from xdrive import *
start(sys.argv[1:])
key("3")
expect_title("shadows area")
key("7")
expect_title("ambient traced")
key("m")
expect_title("frameless")
key("m")
for k in ["1", "2", "3", "4", "5", "6", "7", "bracketleft", "bracketright", "minus", "equal", "minus",
          "comma", "comma", "period", "period", "m", "w", "m", "f", "r"]:
    if not alive():
        break
    key(k, hold=0.3 if k == "w" else 0.05)
drag(1, 30, 10)   # orbit
drag(3, -20, 5)   # look
for button in (4, 5, 4):  # scroll
    xtst.XTestFakeButtonEvent(d, button, 1, 0)
    xtst.XTestFakeButtonEvent(d, button, 0, 0)
    pause(0.2)
key("a", hold=0.2)
key("e", hold=0.2)
x11.XResizeWindow(d, xdrive.window, 200, 150)
pause(2.0)
key("p")
pause(2.0)
sys.exit(finish())
PY
cd "$tmp" || exit 1
if ! XDRIVE_DIR="$root/tests/cli" "$root/tools/xvfb-run.sh" python3 "$tmp/drive.py" "$whitted" view "$root/scenes/default.json" --width 160 \
    --height 120 ${VIEWER_TEST_VALIDATION:---validation} >"$tmp/log" 2>&1; then
  echo "FAIL: the interactive session failed:"; cat "$tmp/log"; exit 1
fi
shot="$(ls "$tmp"/whitted-*.png 2>/dev/null | head -n 1)"
if [ -z "$shot" ]; then echo "FAIL: P wrote no screenshot:"; cat "$tmp/log"; exit 1; fi
size="$(python3 -c 'import struct,sys; d=open(sys.argv[1],"rb").read(24); print("%dx%d" % struct.unpack(">II", d[16:24]))' "$shot")"
if [ "$size" != "200x150" ]; then echo "FAIL: the screenshot after the resize is $size, want 200x150"; cat "$tmp/log"; exit 1; fi
# Knob keys switch kernel variants, which lavapipe takes seconds to create and compile; the
# viewer creates them on a worker thread and waits for frames while handling events, so its
# window never goes a second without handling its events (it went 1.7 s and more before).
stall="$(sed -n 's/.*longest time without handling window events \([0-9]*\) ms.*/\1/p' "$tmp/log")"
if [ -z "$stall" ]; then echo "FAIL: the viewer reported no event-handling figure:"; cat "$tmp/log"; exit 1; fi
if [ "$stall" -ge 1000 ]; then echo "FAIL: the window went $stall ms without handling events"; cat "$tmp/log"; exit 1; fi
echo "viewer interactive session: every key, drags, scroll, resize and a $size screenshot, no validation message, longest time without handling events $stall ms"
