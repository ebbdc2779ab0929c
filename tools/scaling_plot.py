#!/usr/bin/env python3
"""The scaling benchmark's plot (issue 28, docs/scaling.md): BVH build time, peak memory per
primitive and the 640x480 frame against the primitive count, for the sphere clouds (PLY) and
the triangle soups of tools/bench_spheres.sh, with Embree's build times beside them.

usage: tools/scaling_plot.py TABLE OUT.svg [--embree-spheres N:MS,...] [--embree-triangles N:MS,...]

TABLE is the output of tools/bench_spheres.sh (its markdown rows; the triangle rows are those
of FORMATS=tri, file "tri"). OUT.svg and OUT.png are written atomically.
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from plot_common import plt, save_figure  # noqa: E402


def rows(path):
    out = []
    for line in open(path):
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) < 9 or not cells[0].isdigit():
            continue
        try:
            out.append({"n": int(cells[0]), "file": cells[1], "build": float(cells[4]),
                        "frame": float(cells[6]), "bytes": float(cells[8])})
        except ValueError:
            continue  # a failed run's row
    return out


def pairs(text):
    out = []
    for item in filter(None, (text or "").split(",")):
        n, ms = item.split(":")
        out.append((int(float(n)), float(ms)))
    return sorted(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("table")
    ap.add_argument("out")
    ap.add_argument("--embree-spheres")
    ap.add_argument("--embree-triangles")
    a = ap.parse_args()
    data = rows(a.table)
    if not data:
        sys.exit("scaling_plot.py: %s: no table rows" % a.table)
    kinds = [("ply", "spheres (PLY)", "tab:blue", pairs(a.embree_spheres)),
             ("tri", "triangles (PLY)", "tab:orange", pairs(a.embree_triangles))]
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6))
    for key, label, colour, embree in kinds:
        pts = sorted((r for r in data if r["file"] == key), key=lambda r: r["n"])
        if not pts:
            continue
        ns = [r["n"] for r in pts]
        axes[0].plot(ns, [r["build"] / 1e3 for r in pts], "o-", color=colour, label="whitted, " + label)
        if embree:
            axes[0].plot([n for n, _ in embree], [ms / 1e3 for _, ms in embree], "s--", color=colour,
                         alpha=0.6, label="Embree 3.13, " + label)
        axes[1].plot(ns, [r["bytes"] for r in pts], "o-", color=colour, label=label)
        axes[2].plot(ns, [r["frame"] for r in pts], "o-", color=colour, label=label)
    axes[1].axhline(150, color="tab:blue", lw=0.8, ls=":", label="target, spheres (150 B)")
    axes[1].axhline(200, color="tab:orange", lw=0.8, ls=":", label="target, triangles (200 B)")
    titles = ["BVH build (s, 2 threads)", "peak memory per primitive (B)", "640x480 frame (ms)"]
    for ax, title in zip(axes, titles):
        ax.set_xscale("log")
        ax.set_xlabel("primitives")
        ax.set_title(title)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_yscale("log")
    axes[1].set_yscale("log")
    axes[0].legend(fontsize=7)
    axes[1].legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, a.out)


if __name__ == "__main__":
    main()
