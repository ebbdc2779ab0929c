#!/usr/bin/env bash
# The viewer's window goes away mid-frame: (1) the window is closed the way a window manager
# closes it (a WM_DELETE_WINDOW client message, sent while frames are in flight): the viewer
# quits with exit 0 and no validation message; (2) the X server dies under the viewer: it exits
# with an error (not a crash, not a hang). Both under a private Xvfb, bounded by timeouts; the
# killed server's lock file and socket are removed (/tmp/.X*-lock, /tmp/.X11-unix/X*).
set -u
whitted="$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"; root="$2"
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
if ! command -v Xvfb >/dev/null 2>&1; then echo "FAIL: Xvfb is missing (tools/install-deps.sh)"; exit 1; fi
cat >"$tmp/close.py" <<'PY'
# close.py MODE COMMAND...: starts COMMAND (the viewer), waits for its window and a few frames,
# then MODE "close" sends WM_DELETE_WINDOW, MODE "kill-server" kills the X server (its pid in
# $XVFB_PID). Exits with the viewer's status, 124 when it did not exit within 60 s.
import ctypes, os, signal, subprocess, sys, time
sys.path.insert(0, os.environ["XDRIVE_DIR"])
import xdrive  # the display, the viewer's process and its window (tests/cli/xdrive.py)

mode, cmd = sys.argv[1], sys.argv[2:]
x11, d = xdrive.x11, xdrive.d
Display, Window, Atom = ctypes.c_void_p, ctypes.c_ulong, ctypes.c_ulong
x11.XInternAtom.restype = Atom
x11.XInternAtom.argtypes = [Display, ctypes.c_char_p, ctypes.c_int]


class ClientMessage(ctypes.Structure):
    _fields_ = [("type", ctypes.c_int), ("serial", ctypes.c_ulong), ("send_event", ctypes.c_int),
                ("display", Display), ("window", Window), ("message_type", Atom), ("format", ctypes.c_int),
                ("data", ctypes.c_long * 5)]


class XEvent(ctypes.Union):
    _fields_ = [("xclient", ClientMessage), ("pad", ctypes.c_long * 24)]


x11.XSendEvent.argtypes = [Display, Window, ctypes.c_int, ctypes.c_long, ctypes.POINTER(XEvent)]

xdrive.start(cmd)  # up to 60 s for the window: scene load, device, first kernel compilation
viewer, window = xdrive.viewer, xdrive.window
time.sleep(3.0)  # frames in flight
if viewer.poll() is not None:
    sys.exit("FAIL: the viewer quit on its own (exit %s)" % viewer.poll())
if mode == "close":
    e = XEvent()
    e.xclient.type = 33  # ClientMessage
    e.xclient.window = window
    e.xclient.message_type = x11.XInternAtom(d, b"WM_PROTOCOLS", 0)
    e.xclient.format = 32
    e.xclient.data[0] = x11.XInternAtom(d, b"WM_DELETE_WINDOW", 0)
    e.xclient.data[1] = 0  # CurrentTime
    x11.XSendEvent(d, window, 0, 0, ctypes.byref(e))
    x11.XFlush(d)
else:
    os.kill(int(os.environ["XVFB_PID"]), signal.SIGKILL)
try:
    sys.exit(viewer.wait(timeout=60))
except subprocess.TimeoutExpired:
    viewer.kill()
    print("FAIL: the viewer did not exit within 60 s", file=sys.stderr)
    sys.exit(124)
PY
fail=0
export XDRIVE_DIR="$root/tests/cli"
cd "$tmp" || exit 1
view=("$whitted" view "$root/scenes/default.json" --width 320 --height 240 --spp 4 --validation)

timeout 150 "$root/tools/xvfb-run.sh" python3 "$tmp/close.py" close "${view[@]}" >"$tmp/close.log" 2>&1
rc=$?
if [ "$rc" -ne 0 ] || grep -qi "validation\|error" "$tmp/close.log"; then
  echo "FAIL: closing the window mid-frame -> exit $rc (want 0, no message):"; cat "$tmp/close.log"; fail=1
fi

# The server dies: a private Xvfb started here, so its pid is known.
n=""
for i in $(seq 170 230); do
  if [ ! -e "/tmp/.X$i-lock" ] && [ ! -e "/tmp/.X11-unix/X$i" ]; then n="$i"; break; fi
done
Xvfb ":$n" -screen 0 640x480x24 -nolisten tcp >"$tmp/xvfb.log" 2>&1 &
xvfb=$!
disown "$xvfb"  # killed on purpose below: no job report
# A server killed by SIGKILL cannot remove its lock file and socket: remove them for it, once
# it is gone, when the lock names this server (also if the script stops early).
stop_xvfb() {
  kill "$xvfb" 2>/dev/null
  for _ in $(seq 1 100); do kill -0 "$xvfb" 2>/dev/null || break; sleep 0.05; done
  if [ -e "/tmp/.X$n-lock" ] && [ "$(tr -dc '0-9' <"/tmp/.X$n-lock")" = "$xvfb" ]; then
    rm -f "/tmp/.X$n-lock" "/tmp/.X11-unix/X$n"
  fi
}
trap 'stop_xvfb; rm -rf "$tmp"' EXIT
for _ in $(seq 1 100); do [ -e "/tmp/.X11-unix/X$n" ] && break; sleep 0.05; done
DISPLAY=":$n" XVFB_PID="$xvfb" timeout 150 python3 "$tmp/close.py" kill-server "${view[@]}" >"$tmp/kill.log" 2>&1
rc=$?
stop_xvfb
for f in "/tmp/.X$n-lock" "/tmp/.X11-unix/X$n"; do
  [ ! -e "$f" ] || { echo "FAIL: the killed X server's $f is left behind"; fail=1; }
done
if [ "$rc" -eq 0 ] || [ "$rc" -eq 124 ] || [ "$rc" -gt 128 ] || [ "$rc" -lt 0 ]; then
  echo "FAIL: the X server died mid-frame -> exit $rc (want a clean error exit, no crash, no hang):"
  cat "$tmp/kill.log"; fail=1
fi
if [ "$fail" -ne 0 ]; then exit 1; fi
echo "window faults: closed mid-frame -> exit 0, no message; X server gone -> exit $rc with: $(grep -v '^$' "$tmp/kill.log" | tail -n 1)"
