#!/usr/bin/env python3
"""Renders a sequence with `whitted render --time-range` and tiles its frames into one strip
(PNG), each labelled with its time: the README's picture of an animation.

  tools/anim_strip.py [--whitted build/whitted] SCENE START:END FPS OUT.png [render options...]
"""
import argparse
import glob
import os
import subprocess
import tempfile

import matplotlib

matplotlib.use("Agg")
import matplotlib.image as mpimg  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--whitted", default="build/whitted")
    ap.add_argument("scene")
    ap.add_argument("range")
    ap.add_argument("fps", type=float)
    ap.add_argument("out")
    ap.add_argument("options", nargs=argparse.REMAINDER)
    a = ap.parse_args()
    start = float(a.range.split(":")[0])
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run([a.whitted, "render", a.scene, "--time-range", a.range, "--fps", str(a.fps), "-o",
                        os.path.join(tmp, "f_%03d.png"), "--no-progress"] + a.options, check=True)
        frames = sorted(glob.glob(os.path.join(tmp, "f_*.png")))
        images = [mpimg.imread(f) for f in frames]
    h, w = images[0].shape[:2]
    fig, axes = plt.subplots(1, len(images), figsize=(len(images) * w / 100.0, h / 100.0 + 0.3), dpi=100)
    for k, (ax, img) in enumerate(zip(axes if len(images) > 1 else [axes], images)):
        ax.imshow(img)
        ax.set_axis_off()
        ax.set_title("t = %.2f s" % (start + k / a.fps), fontsize=8)
    fig.subplots_adjust(left=0, right=1, bottom=0, top=0.9, wspace=0.02)
    fig.savefig(a.out + ".tmp.png")
    os.replace(a.out + ".tmp.png", a.out)


if __name__ == "__main__":
    main()
