#!/usr/bin/env python3
"""Log-log scaling plot of `whitted bench` results (matplotlib), as PNG and SVG.

usage: tools/bench_plot.py RUN OUT.svg [LOG]

RUN is a run of the benchmark log (LOG, default docs/bench/log.jsonl; tools/bench_log.py), the
committed plot's is 2026-12-14-scaling (tools/bench_scaling.sh).

Writes OUT.svg and OUT.png (OUT.png or a bare OUT name the same pair). Left panel:
primary-ray trace time per million rays (ms) against primitive count, whitted on the device
and Embree single rays; right panel: BVH build time (whitted's binned SAH and Embree's build)
against primitive count. One line per SPD family: solid with dots for whitted, dashed with
squares for Embree.
"""
import math
import os
import re
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bench_log  # noqa: E402
from plot_common import plt, save_figure  # noqa: E402

from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402
from matplotlib.ticker import FuncFormatter, LogLocator, NullLocator  # noqa: E402

COLORS = {"balls": "#1f77b4", "tetra": "#d62728", "teapot": "#2ca02c", "mount": "#9467bd",
          "other": "#555555"}


def family(scene):
    m = re.match(r"([a-z]+)_s\d+\.nff$", scene)
    return m.group(1) if m else "other"


def decades(values):
    """The smallest range of whole decades holding every positive value."""
    vals = [v for v in values if v > 0]
    return 10.0 ** math.floor(math.log10(min(vals))), 10.0 ** math.ceil(math.log10(max(vals)))


def panel(ax, title, ylabel, series):
    ax.set_title(title, fontsize=13)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("primitives")
    ax.set_ylabel(ylabel)
    points = [p for pts in series.values() for p in pts]
    ax.set_xlim(*decades(p[0] for p in points))
    ax.set_ylim(*decades(p[1] for p in points))
    ax.xaxis.set_major_locator(LogLocator(base=10, subs=(1.0,), numticks=30))
    ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: "1e%d" % round(math.log10(v))))
    ax.yaxis.set_major_locator(LogLocator(base=10, subs=(1.0,), numticks=30))
    ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: "%g" % v))
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_minor_locator(NullLocator())
    ax.grid(True, color="#dddddd", linewidth=0.8)
    ax.set_axisbelow(True)
    for (fam, embree), pts in sorted(series.items()):
        pts = sorted(p for p in pts if p[1] > 0)
        if not pts:
            continue
        ax.plot([p[0] for p in pts], [p[1] for p in pts], color=COLORS.get(fam, COLORS["other"]), linewidth=2,
                linestyle=(0, (5, 4)) if embree else "-", marker="s" if embree else "o", markersize=5)


def main():
    if len(sys.argv) not in (3, 4):
        sys.exit(__doc__.strip().splitlines()[2])
    rows = bench_log.rows(sys.argv[3] if len(sys.argv) == 4 else bench_log.LOG, sys.argv[1])
    trace, build = {}, {}
    for r in rows:
        fam, n = family(r["scene"]), r["primitives"]
        if r.get("primary_mrays", 0) > 0:
            trace.setdefault((fam, False), []).append((n, 1e3 / r["primary_mrays"]))
        if r.get("embree_primary_mrays", 0) > 0:
            trace.setdefault((fam, True), []).append((n, 1e3 / r["embree_primary_mrays"]))
        build.setdefault((fam, False), []).append((n, max(r["build_ms"], 1e-3)))
        if r.get("embree_build_ms", 0) > 0:
            build.setdefault((fam, True), []).append((n, r["embree_build_ms"]))

    fig = plt.figure(figsize=(9.8, 4.7))
    panel(fig.add_axes([0.1, 0.2, 0.38, 0.68]), "primary rays: ms per million rays", "ms / Mray (log)", trace)
    panel(fig.add_axes([0.6, 0.2, 0.38, 0.68]), "BVH build time", "build ms (log)", build)
    handles = [Patch(color=COLORS.get(fam, COLORS["other"]), label=fam) for fam in sorted({f for f, _ in trace})]
    handles.append(Line2D([], [], color="#555555", linewidth=2, marker="o", markersize=5,
                          label="whitted (lavapipe)"))
    handles.append(Line2D([], [], color="#555555", linewidth=2, linestyle=(0, (5, 4)), marker="s", markersize=5,
                          label="Embree (single rays / its build)"))
    fig.legend(handles=handles, loc="lower left", bbox_to_anchor=(0.06, 0.0), ncol=len(handles), frameon=False,
               fontsize=9, handlelength=2.2, columnspacing=1.2)
    for out in save_figure(fig, sys.argv[2]):
        print("wrote", out)


if __name__ == "__main__":
    main()
