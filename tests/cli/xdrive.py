"""Drives whitted's viewer under an X server through XTest (python3 + ctypes, no extra
packages), for the viewer's tests: `import xdrive` then `xdrive.start(cmd)` launches the
viewer and waits for its window; key, drag, title and expect_title act on it; finish quits."""
import ctypes, subprocess, sys, time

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
viewer = None
window = None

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

def start(cmd):
    """Launches the viewer and waits for its window (up to 60 s: scene load, device, first
    kernel compilation), then puts the pointer over it (focus follows it without a window
    manager)."""
    global viewer, window
    viewer = subprocess.Popen(cmd)
    for _ in range(600):
        window = find_window()
        if window or not alive():
            break
        time.sleep(0.1)
    if not window:
        viewer.kill()
        sys.exit("FAIL: the viewer window never appeared (exit %s)" % viewer.poll())
    xtst.XTestFakeMotionEvent(d, -1, 60, 60, 0)
    pause(1.0)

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


def finish():
    """Esc, then the viewer's exit code (a failure when it does not quit within 60 s)."""
    key("Escape")
    try:
        return viewer.wait(timeout=60)
    except subprocess.TimeoutExpired:
        viewer.kill()
        sys.exit("FAIL: the viewer did not quit on Esc")
