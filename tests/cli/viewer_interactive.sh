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
import ctypes, subprocess, sys, time

cmd = sys.argv[1:]
x11 = ctypes.CDLL("libX11.so.6")
xtst = ctypes.CDLL("libXtst.so.6")
Display = ctypes.c_void_p
Window = ctypes.c_ulong
x11.XOpenDisplay.restype = Display
x11.XOpenDisplay.argtypes = [ctypes.c_char_p]
x11.XDefaultRootWindow.restype = Window
x11.XDefaultRootWindow.argtypes = [Display]
x11.XQueryTree.argtypes = [Display, Window, ctypes.POINTER(Window), ctypes.POINTER(Window),
                           ctypes.POINTER(ctypes.POINTER(Window)), ctypes.POINTER(ctypes.c_uint)]
x11.XFetchName.argtypes = [Display, Window, ctypes.POINTER(ctypes.c_char_p)]
x11.XStringToKeysym.restype = ctypes.c_ulong
x11.XStringToKeysym.argtypes = [ctypes.c_char_p]
x11.XKeysymToKeycode.restype = ctypes.c_ubyte
x11.XKeysymToKeycode.argtypes = [Display, ctypes.c_ulong]
x11.XFlush.argtypes = [Display]
x11.XResizeWindow.argtypes = [Display, Window, ctypes.c_uint, ctypes.c_uint]
xtst.XTestFakeKeyEvent.argtypes = [Display, ctypes.c_uint, ctypes.c_int, ctypes.c_ulong]
xtst.XTestFakeButtonEvent.argtypes = [Display, ctypes.c_uint, ctypes.c_int, ctypes.c_ulong]
xtst.XTestFakeMotionEvent.argtypes = [Display, ctypes.c_int, ctypes.c_int, ctypes.c_int, ctypes.c_ulong]

d = x11.XOpenDisplay(None)
if not d:
    sys.exit("FAIL: cannot open the display")
viewer = subprocess.Popen(cmd)

def find_window():
    root, parent = Window(), Window()
    children, n = ctypes.POINTER(Window)(), ctypes.c_uint()
    x11.XQueryTree(d, x11.XDefaultRootWindow(d), ctypes.byref(root), ctypes.byref(parent),
                   ctypes.byref(children), ctypes.byref(n))
    for i in range(n.value):
        name = ctypes.c_char_p()
        if x11.XFetchName(d, children[i], ctypes.byref(name)) and name.value and name.value.startswith(b"whitted"):
            return children[i]
    return None

def alive():
    return viewer.poll() is None

window = None
for _ in range(600):  # up to 60 s: scene load, device, first kernel compilation
    window = find_window()
    if window or not alive():
        break
    time.sleep(0.1)
if not window:
    viewer.kill()
    sys.exit("FAIL: the viewer window never appeared (exit %s)" % viewer.poll())

def pause(s=0.4):
    x11.XFlush(d)
    time.sleep(s)

def key(name, hold=0.05):
    code = x11.XKeysymToKeycode(d, x11.XStringToKeysym(name.encode()))
    xtst.XTestFakeKeyEvent(d, code, 1, 0)
    pause(hold)
    xtst.XTestFakeKeyEvent(d, code, 0, 0)
    pause()

def drag(button, dx, dy):
    xtst.XTestFakeMotionEvent(d, -1, 60, 60, 0)
    pause(0.1)
    xtst.XTestFakeButtonEvent(d, button, 1, 0)
    for i in range(1, 6):
        xtst.XTestFakeMotionEvent(d, -1, 60 + dx * i // 5, 60 + dy * i // 5, 0)
        pause(0.1)
    xtst.XTestFakeButtonEvent(d, button, 0, 0)
    pause()

def title():
    name = ctypes.c_char_p()
    x11.XFetchName(d, window, ctypes.byref(name))
    return (name.value or b"").decode()

def expect_title(text):
    # The title bar shows the settings, refreshed every half second, between frames: up to 30 s,
    # as a frame under ASan on a loaded 2-core machine takes up to 8 s.
    for _ in range(300):
        if text in title():
            return
        time.sleep(0.1)
    viewer.kill()
    sys.exit("FAIL: the title never showed '%s'; it reads '%s'" % (text, title()))

xtst.XTestFakeMotionEvent(d, -1, 60, 60, 0)  # focus follows the pointer without a window manager
pause(1.0)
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
x11.XResizeWindow(d, window, 200, 150)
pause(2.0)
key("p")
pause(2.0)
key("Escape")
try:
    rc = viewer.wait(timeout=60)
except subprocess.TimeoutExpired:
    viewer.kill()
    sys.exit("FAIL: the viewer did not quit on Esc")
sys.exit(rc)
PY
cd "$tmp" || exit 1
if ! "$root/tools/xvfb-run.sh" python3 "$tmp/drive.py" "$whitted" view "$root/scenes/default.json" --width 160 \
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
