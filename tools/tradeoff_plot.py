#!/usr/bin/env python3
"""Plots of `whitted tradeoff` tables (matplotlib), as PNG and SVG.

  tools/tradeoff_plot.py STEM.json [...]       error (RMSE, log) against render time (log),
                                               every point labelled, the Pareto front marked
  tools/tradeoff_plot.py bvh_STEM.json [...]   BVH builder settings: trace time against build
                                               time, and the frame time of a rebuilt scene

Each plot is written next to its table as STEM.png and STEM.svg (or, for a single input, as
OUT.png and OUT.svg with -o OUT, OUT.svg or OUT.png).
With --markdown the tables are printed as Markdown instead (for docs/tradeoff/README.md).
"""
import argparse
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from plot_common import plt, save_figure  # noqa: E402

from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.ticker import FuncFormatter, LogLocator  # noqa: E402

GROUP_COLOURS = {
    "default": "#000000",
    "spp": "#1f77b4",
    "shadows": "#d62728",
    "ambient": "#2ca02c",
    "depth": "#9467bd",
    "min-weight": "#8c564b",
    "specialize": "#e377c2",
    "metal": "#7f7f7f",
    "combo": "#ff7f0e",
    "ladder": "#17becf",  # the quality ladder's rungs (docs/quality.md), joined in their order
}
LEAF_COLOURS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2"]
PARETO = "#ff7f0e"
BUDGET = "#222222"  # what render --budget-ms chose (tradeoff --budgets)
RMSE_FLOOR = 1e-7  # an RMSE of 0 (the reference itself) still goes on a log axis

# Candidate label offsets from a point, in points (x right, y up), tried in order: next to the
# marker first, then farther out (with a leader line).
LABEL_OFFSETS = [(7, -3), (-7, -3), (7, 6), (-7, 6), (7, -12), (-7, -12), (0, 9), (0, -16),
                 (12, 14), (-12, 14), (12, -22), (-12, -22), (20, -3), (-20, -3),
                 (16, 24), (-16, 24), (16, -32), (-16, -32), (0, 34), (0, -42), (30, 12), (-30, 12),
                 (30, -20), (-30, -20)]


def fmt(v, _pos=None):
    """A tick value as plain decimals: 0.02, 0.5, 200, 5000 (1e-03 below 0.01)."""
    if v == 0:
        return "0"
    if abs(v) >= 1000:
        return "%.0f" % v
    if abs(v) < 0.01:
        return "%.0e" % v
    return "%.3g" % v


def log_axes(ax, xlabel, ylabel):
    """Log-log axes: labelled ticks at 1, 2 and 5 of each decade (2 and 5 smaller, grey)."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_xscale("log")
    ax.set_yscale("log")
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_locator(LogLocator(base=10, subs=(1.0,)))
        axis.set_minor_locator(LogLocator(base=10, subs=(2.0, 5.0)))
        axis.set_major_formatter(FuncFormatter(fmt))
        axis.set_minor_formatter(FuncFormatter(fmt))
    ax.tick_params(which="minor", labelsize=7, labelcolor="#888888")
    ax.grid(True, which="major", color="#dddddd", linewidth=0.8)
    ax.grid(True, which="minor", color="#f0f0f0", linewidth=0.6)
    ax.set_axisbelow(True)


def place_labels(ax, items, size=8):
    """Greedy label placement: each (x, y, text, colour), in data coordinates, gets the first
    candidate offset whose box overlaps no earlier label or marker and stays inside the axes;
    failing that, the one that overlaps least. Far offsets get a thin leader line."""
    fig = ax.figure
    renderer = fig.canvas.get_renderer()
    to_px = ax.transData.transform
    frame = ax.get_window_extent(renderer)
    marker = 4 * fig.dpi / 72.0
    placed = []
    for x, y in (to_px((it[0], it[1])) for it in items):
        placed.append((x - marker, y - marker, x + marker, y + marker))

    def overlap(a, b):
        return max(0.0, min(a[2], b[2]) - max(a[0], b[0])) * max(0.0, min(a[3], b[3]) - max(a[1], b[1]))

    for x, y, text, colour in sorted(items, key=lambda it: it[0]):
        label = ax.annotate(text, (x, y), xytext=(0, 0), textcoords="offset points", fontsize=size,
                            color=colour, va="baseline")
        best = None
        for dx, dy in LABEL_OFFSETS:
            label.set_position((dx, dy))
            label.set_horizontalalignment("left" if dx > 0 else "right" if dx < 0 else "center")
            e = label.get_window_extent(renderer)
            box = (e.x0, e.y0, e.x1, e.y1)
            outside = box[0] < frame.x0 or box[2] > frame.x1 or box[1] < frame.y0 or box[3] > frame.y1
            cost = sum(overlap(box, p) for p in placed) + (1e9 if outside else 0.0)
            if best is None or cost < best[0]:
                best = (cost, dx, dy, label.get_horizontalalignment(), box)
            if cost == 0:
                break
        _, dx, dy, ha, box = best
        label.remove()
        far = abs(dx) > 8 or abs(dy) > 13
        ax.annotate(text, (x, y), xytext=(dx, dy), textcoords="offset points", fontsize=size, color=colour,
                    ha=ha, va="baseline",
                    arrowprops=dict(arrowstyle="-", color="#bbbbbb", linewidth=0.6, shrinkA=0, shrinkB=2)
                    if far else None)
        placed.append(box)


def plot_sweep(data):
    pts = [p for p in data["points"] if p.get("gpu_ms") and p.get("rmse") is not None]
    ref = data.get("reference", {})
    floor = (ref.get("seed_check") or {}).get("noise_rmse")
    fig = plt.figure(figsize=(9.0, 6.2))
    ax = fig.add_axes([0.09, 0.1, 0.69, 0.78])
    log_axes(ax, "render time, ms (median of GPU timestamps, log)", "RMSE vs reference (linear HDR, log)")
    fig.text(0.09, 0.965, "%s: error against render time" % data.get("stem", "?"), fontsize=13, weight="bold",
             va="top")
    fig.text(0.09, 0.93, "%dx%d, %s\nreference: %s, seed %s" % (
        data["width"], data["height"], data.get("device", "?"), ref.get("describe", "?"),
        ref.get("settings", {}).get("seed", "?")), fontsize=9, color="#444444", va="top", linespacing=1.4)

    def rmse(p):
        return max(p["rmse"], RMSE_FLOOR)

    for p in pts:
        ax.plot(p["gpu_ms"], rmse(p), "o", markersize=6, color=GROUP_COLOURS.get(p["group"], "#333333"),
                zorder=3)
    front = sorted((p for p in pts if p.get("pareto")), key=lambda p: p["gpu_ms"])
    if front:
        ax.plot([p["gpu_ms"] for p in front], [rmse(p) for p in front], "-", color=PARETO, linewidth=2,
                zorder=2)
        ax.plot([p["gpu_ms"] for p in front], [rmse(p) for p in front], "o", markersize=12,
                markerfacecolor="none", markeredgecolor=PARETO, markeredgewidth=2, zorder=2)
    # The quality ladder, cheapest rung first, against the front.
    rungs = [p for p in pts if p["group"] == "ladder"]
    if rungs:
        ax.plot([p["gpu_ms"] for p in rungs], [rmse(p) for p in rungs], "-", color=GROUP_COLOURS["ladder"],
                linewidth=1.5, zorder=2)
    # What --budget-ms chose at each budget (tradeoff --budgets): its time and error, joined.
    budgets = [b for b in data.get("budgets", []) if b.get("gpu_ms") and b.get("rmse") is not None]
    if budgets:
        ax.plot([b["gpu_ms"] for b in budgets], [rmse(b) for b in budgets], "x--", color=BUDGET, markersize=8,
                markeredgewidth=2, linewidth=1, zorder=4)
    if floor:
        ax.axhline(floor, color="#999999", linewidth=1, linestyle=(0, (5, 4)), zorder=1)
    # Limits on quarter decades around the data (and the noise floor), as the old plots had.
    ys = [rmse(p) for p in pts] + [rmse(b) for b in budgets] + ([floor] if floor else [])
    xs = [p["gpu_ms"] for p in pts] + [b["gpu_ms"] for b in budgets]
    ax.set_xlim(*quarter_decades(min(xs), max(xs)))
    ax.set_ylim(*quarter_decades(min(ys), max(ys)))
    if floor:
        ax.annotate("reference noise (seed-to-seed / sqrt 2)", (1, floor), xycoords=("axes fraction", "data"),
                    xytext=(-4, 4), textcoords="offset points", ha="right", fontsize=8, color="#777777")
    place_labels(ax, [(p["gpu_ms"], rmse(p), p["name"], GROUP_COLOURS.get(p["group"], "#333333"))
                      for p in pts])

    groups = []
    for p in pts:
        if p["group"] not in groups:
            groups.append(p["group"])
    handles = [Line2D([], [], linestyle="none", marker="o", markersize=6, color=GROUP_COLOURS.get(g, "#333333"),
                      label=g) for g in groups]
    handles.append(Line2D([], [], color=PARETO, linewidth=2, marker="o", markersize=12, markerfacecolor="none",
                          markeredgewidth=2, label="Pareto front"))
    if rungs:
        handles.append(Line2D([], [], color=GROUP_COLOURS["ladder"], linewidth=1.5, marker="o", markersize=6,
                              label="quality ladder"))
    if budgets:
        handles.append(Line2D([], [], color=BUDGET, linewidth=1, linestyle="--", marker="x", markersize=8,
                              markeredgewidth=2, label="--budget-ms"))
    handles.append(Line2D([], [], color="#999999", linewidth=1, linestyle=(0, (5, 4)), label="reference noise"))
    fig.legend(handles=handles, loc="upper left", bbox_to_anchor=(0.795, 0.88), frameon=False)
    return fig


def quarter_decades(lo, hi):
    """The range [lo, hi] widened to quarter decades (log10 multiples of 0.25)."""
    a = math.floor(math.log10(max(lo, 1e-12)) * 4) / 4
    b = math.ceil(math.log10(max(hi, 1e-12)) * 4) / 4
    if b <= a:
        b = a + 0.25
    return 10 ** a, 10 ** b


def plot_bvh(data):
    rows = data["rows"]
    leaves = sorted({r["leaf"] for r in rows})
    splits = sorted({r.get("splits", 0.0) for r in rows})
    styles = ["-", "--", ":", "-."]
    fig = plt.figure(figsize=(11.0, 4.7))
    fig.text(0.07, 0.975, "%s: BVH builder settings" % data.get("stem", "?"), fontsize=13, weight="bold",
             va="top")
    fig.text(0.07, 0.925, "%s primitives, %dx%d primary + shadow, %s" % (
        data.get("primitives", "?"), data["width"], data["height"], data.get("device", "?")), fontsize=9,
        color="#444444", va="top")
    panels = [("trace_ms", "static frame: trace time, ms"),
              ("rebuild_frame_ms", "rebuilt every frame: build+upload+trace, ms")]
    for i, (key, ylabel) in enumerate(panels):
        ax = fig.add_axes([0.07 + i * 0.43, 0.13, 0.35, 0.74])
        log_axes(ax, "BVH build time, ms (log)", ylabel)
        labels = []
        for j, leaf in enumerate(leaves):
            colour = LEAF_COLOURS[j % len(LEAF_COLOURS)]
            for m, sp in enumerate(splits):
                series = sorted((r for r in rows if r["leaf"] == leaf and r.get("splits", 0.0) == sp),
                                key=lambda r: r["bins"])
                ax.plot([r["build_ms"] for r in series], [r[key] for r in series], styles[m % len(styles)],
                        marker="o", color=colour, linewidth=1.2, markersize=5)
                labels += [(r["build_ms"], r[key], "b%d" % r["bins"], colour) for r in series]
        best = min(rows, key=lambda r: r[key])  # the best configuration of this panel
        ax.plot(best["build_ms"], best[key], "o", markersize=14, markerfacecolor="none", markeredgecolor="#000000",
                markeredgewidth=1.5)
        ax.set_xlim(*quarter_decades(min(r["build_ms"] for r in rows), max(r["build_ms"] for r in rows)))
        ax.set_ylim(*quarter_decades(min(r[key] for r in rows), max(r[key] for r in rows)))
        place_labels(ax, labels, 7)
    handles = [Line2D([], [], color=LEAF_COLOURS[j % len(LEAF_COLOURS)], marker="o", markersize=5,
                      label="leaf %d" % leaf) for j, leaf in enumerate(leaves)]
    if len(splits) > 1:
        handles += [Line2D([], [], color="#444444", linestyle=styles[m % len(styles)], label="splits %g" % sp)
                    for m, sp in enumerate(splits)]
    handles.append(Line2D([], [], linestyle="none", label="bN = N bins"))
    handles.append(Line2D([], [], linestyle="none", marker="o", markersize=14, markerfacecolor="none",
                          markeredgecolor="#000000", markeredgewidth=1.5, label="best"))
    fig.legend(handles=handles, loc="upper left", bbox_to_anchor=(0.86, 0.87), frameon=False, fontsize=9,
               handlelength=1.5)
    return fig


def markdown(data):
    lines = []
    if "rows" in data:
        lines.append("| bins | leaf | splits | references | build ms | trace ms | rebuild frame ms | SAH cost | nodes "
                     "| Mrays/s |")
        lines.append("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
        for r in data["rows"]:
            lines.append("| %d | %d | %g | %s | %.1f | %.2f | %.1f | %.2f | %d | %.2f |" % (
                r["bins"], r["leaf"], r.get("splits", 0.0), r.get("references", "-"), r["build_ms"], r["trace_ms"],
                r["rebuild_frame_ms"], r["sah_cost"], r["nodes"], r["mrays_per_s"]))
    else:
        lines.append("| point | ms (median) | ms (min) | rays | RMSE | PSNR dB | SSIM | Pareto |")
        lines.append("|---|---:|---:|---:|---:|---:|---:|:---:|")
        for p in sorted(data["points"], key=lambda p: p["gpu_ms"]):
            psnr = "inf" if p["psnr"] is None else "%.2f" % p["psnr"]
            lost = " (lost samples)" if p.get("lost_samples") else ""
            lines.append("| %s%s | %.1f | %.1f | %d | %.5f | %s | %.4f | %s |" % (
                p["name"], lost, p["gpu_ms"], p["gpu_ms_min"], p["rays"], p["rmse"], psnr, p["ssim"],
                "*" if p["pareto"] else ""))
        if data.get("budgets"):
            lines.append("")
            lines.append("| budget ms | --budget-ms chose | ms | ms / budget | RMSE | the sweep's best within the budget "
                         "| RMSE / best |")
            lines.append("|---:|---|---:|---:|---:|---|---:|")
            for b in data["budgets"]:
                best = b.get("best_sweep_rmse_within_budget")
                lines.append("| %.1f | %s, spp %d%s | %.1f | %.2f | %.5f | %s | %s |" % (
                    b["budget_ms"], b["rung"], b["spp"], "" if b["fits"] else " (none fits)", b["gpu_ms"],
                    b["gpu_ms"] / b["budget_ms"], b["rmse"],
                    "%.5f (%s)" % (best, b["best_sweep_point"]) if best and best > 0 else "none as fast",
                    "%.2f" % b["ratio"] if b.get("ratio") and b["ratio"] > 0 else "-"))
    return "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("tables", nargs="+")
    ap.add_argument("-o", "--output", help="OUT, OUT.png or OUT.svg: writes OUT.png and OUT.svg")
    ap.add_argument("--markdown", action="store_true", help="print the tables as Markdown, write no plot")
    a = ap.parse_args()
    if a.output and len(a.tables) != 1:
        sys.exit("tradeoff_plot.py: -o needs exactly one table")
    for t in a.tables:
        with open(t) as f:
            data = json.load(f)
        if a.markdown:
            print("### %s\n" % data.get("stem", t))
            print(markdown(data))
            continue
        fig = plot_bvh(data) if "rows" in data else plot_sweep(data)
        for out in save_figure(fig, a.output or os.path.splitext(t)[0]):
            print("wrote", out)


if __name__ == "__main__":
    main()
