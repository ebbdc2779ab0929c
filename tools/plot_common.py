"""What tools/tradeoff_plot.py and tools/bench_plot.py share: matplotlib on the Agg backend
(no display), one style, and a figure saved as PNG and SVG with the same content, each file
written atomically (a temporary file in the same directory, then a rename).

matplotlib comes from Debian's python3-matplotlib (tools/install-deps.sh), which installs for
/usr/bin/python3; run from another interpreter without it (a pyenv shim, say), the scripts
restart themselves under /usr/bin/python3.
"""
import os
import sys

SYSTEM_PYTHON = "/usr/bin/python3"

try:
    import matplotlib
except ImportError:
    if (os.access(SYSTEM_PYTHON, os.X_OK)
            and os.path.realpath(sys.executable) != os.path.realpath(SYSTEM_PYTHON)):
        os.execv(SYSTEM_PYTHON, [SYSTEM_PYTHON] + sys.argv)
    sys.exit("%s: matplotlib is missing: install python3-matplotlib (tools/install-deps.sh)"
             % os.path.basename(sys.argv[0]))

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (after choosing the backend)

plt.rcParams.update({
    "font.family": "DejaVu Sans",
    "font.size": 10,
    "axes.titlesize": 10,
    "svg.fonttype": "none",     # text stays text in the SVG: smaller and searchable
    "svg.hashsalt": "whitted",  # stable element ids, so unchanged data gives an unchanged file
})

PNG_DPI = 150  # figures are laid out at 100 dpi (SVG size in px); the PNG is 1.5x that


def output_paths(path):
    """OUT, OUT.svg or OUT.png -> (OUT.png, OUT.svg)."""
    base, ext = os.path.splitext(path)
    if ext.lower() not in (".png", ".svg"):
        base = path
    return base + ".png", base + ".svg"


def save_figure(fig, path):
    """Writes `fig` as OUT.png and OUT.svg (see output_paths), closes it, returns the paths."""
    written = []
    for out in output_paths(path):
        fmt = os.path.splitext(out)[1][1:]
        tmp = "%s.tmp%d" % (out, os.getpid())
        try:
            # No creation date in the SVG, so regenerating the same data changes nothing.
            fig.savefig(tmp, format=fmt, dpi=PNG_DPI if fmt == "png" else 100,
                        metadata={"Date": None} if fmt == "svg" else None)
            os.replace(tmp, out)
        finally:
            if os.path.exists(tmp):
                os.remove(tmp)
        written.append(out)
    plt.close(fig)
    return written
