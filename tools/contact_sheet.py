#!/usr/bin/env python3
"""Renders every glTF sample model under a scenes folder and tiles the images into one
labelled contact sheet (PNG), so that a change to the glTF mapping can be judged at a glance.

  tools/contact_sheet.py [--whitted build/whitted] [--scenes DIR] [--size N] [--out FILE]

DIR defaults to $WHITTED_SCENES/gltf or ../shared/scenes/gltf beside the repository. Each model
is the first .glb or .gltf found in MODEL/glTF-Binary, MODEL/glTF or MODEL itself; extra render
flags per model come from EXTRA below (cameras chosen as the models' READMEs show them). A model
that fails to render is shown as a grey tile with the first line of its error.
"""
import argparse
import glob
import os
import subprocess
import sys
import tempfile

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

# Render flags some models need to show what their README describes (none so far: each file's
# own camera or the framing of its bounds does).
EXTRA = {}


def model_file(folder):
    for sub in ("glTF-Binary", "glTF", "."):
        for ext in ("glb", "gltf"):
            found = sorted(glob.glob(os.path.join(folder, sub, "*." + ext)))
            if found:
                return found[0]
    return None


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    root = os.path.dirname(here)
    default_scenes = os.path.join(os.environ.get("WHITTED_SCENES", os.path.join(root, "..", "shared", "scenes")), "gltf")
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--whitted", default=os.path.join(root, "build", "whitted"))
    ap.add_argument("--scenes", default=default_scenes)
    ap.add_argument("--size", type=int, default=192)
    ap.add_argument("--out", default=os.path.join(root, "docs", "images", "gltf_contact_sheet.png"))
    ap.add_argument("--columns", type=int, default=6)
    args = ap.parse_args()
    if not os.path.isdir(args.scenes):
        sys.exit(f"contact_sheet: no scenes folder {args.scenes}")
    models = sorted(d for d in os.listdir(args.scenes) if os.path.isdir(os.path.join(args.scenes, d)))
    tiles = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in models:
            path = model_file(os.path.join(args.scenes, name))
            if path is None:
                continue
            out = os.path.join(tmp, f"{len(tiles)}.png")
            cmd = [args.whitted, "render", path, "--width", str(args.size), "--height", str(args.size), "-o", out,
                   ] + EXTRA.get(name, [])
            run = subprocess.run(cmd, capture_output=True, text=True)
            if run.returncode == 0:
                tiles.append((name, plt.imread(out), None))
                print(f"{name}: ok", flush=True)
            else:
                err = (run.stderr.strip().splitlines() or ["failed"])[0]
                tiles.append((name, None, err))
                print(f"{name}: {err}", flush=True)
    cols = args.columns
    rows = (len(tiles) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(cols * 2.2, rows * 2.45), squeeze=False)
    for ax in axes.flat:
        ax.axis("off")
    for ax, (name, image, err) in zip(axes.flat, tiles):
        if image is not None:
            ax.imshow(image)
        else:
            ax.imshow([[0.5]], cmap="gray", vmin=0, vmax=1)
            ax.text(0.5, 0.5, err[:60], ha="center", va="center", wrap=True, fontsize=6, transform=ax.transAxes)
        ax.set_title(name, fontsize=8)
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    tmp_out = args.out + ".tmp.png"
    fig.savefig(tmp_out, dpi=100)
    os.replace(tmp_out, args.out)
    print(f"wrote {args.out} ({len(tiles)} models)")


if __name__ == "__main__":
    main()
