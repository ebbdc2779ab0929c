#!/usr/bin/env python3
"""The cost model's benchmark (issue 29): prediction error and budget adherence.

For each scene (by default bench's seven, docs/benchmark.md) and each of three settings points,
`whitted info SCENE --predict KNOBS` predicts the render time (running the pilots the cached
model lacks, once per machine and scene) and `whitted render SCENE KNOBS --stats` measures it
(median of --runs processes, GPU time). Then `render --budget-ms T --stats` for each budget T
says which rung it chose, its predicted and its actual time. Every figure is printed with the
load average beside it (/proc/loadavg): on a shared machine the times swing with the load.

Not a test: it prints figures and checks no bound. Usage:
  tools/budget_bench.py [--build build] [--width 640 --height 360] [--runs 3]
                        [--budgets 100,300,1000] [--json out.jsonl] [SCENE...]
"""
import argparse
import json
import os
import statistics
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# Three points: the paper's defaults, the ladder's interactive rung and a sampled one.
SETTINGS = {
    "default": [],
    "interactive": ["--max-depth", "4", "--shadows", "area", "--light-samples", "4", "--ambient", "exact"],
    "spp4-traced4": ["--spp", "4", "--shadows", "area", "--light-samples", "4", "--ambient", "traced",
                     "--ambient-samples", "4"],
}


def scenes_dir():
    d = os.environ.get("WHITTED_SCENES", "../shared/scenes")
    return d if os.path.isabs(d) else os.path.normpath(os.path.join(ROOT, d))


def bench_scenes():
    s = scenes_dir()
    return [os.path.join(ROOT, "scenes/default.json")] + [
        os.path.join(s, p) for p in ("spd/balls_s4.nff", "spd/gears_s4.nff", "spd/teapot_s12.nff",
                                     "spd/tetra_s6.nff", "gltf/DamagedHelmet/glTF-Binary/DamagedHelmet.glb",
                                     "gltf/Sponza/Sponza.gltf")]


def load():
    with open("/proc/loadavg") as f:
        return " ".join(f.read().split()[:3])


def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit("budget_bench: %s -> exit %d: %s" % (" ".join(cmd), p.returncode, p.stderr.strip()))
    return p.stdout


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenes", nargs="*")
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--width", type=int, default=640)
    ap.add_argument("--height", type=int, default=360)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--budgets", default="100,300,1000")
    ap.add_argument("--settings", default=",".join(SETTINGS), help="which of: " + ", ".join(SETTINGS))
    ap.add_argument("--json", help="append one JSON line per figure to this file")
    a = ap.parse_args()
    whitted = os.path.join(a.build, "whitted")
    size = ["--width", str(a.width), "--height", str(a.height)]
    out = open(a.json, "a") if a.json else None
    errors, ratios = [], []

    def record(row):
        if out:
            out.write(json.dumps(row) + "\n")
            out.flush()

    print("| scene | settings | predicted ms | actual ms (median of %d) | error | load before / after |" % a.runs)
    print("|---|---|---:|---:|---:|---|")
    for scene in a.scenes or bench_scenes():
        name = os.path.basename(scene)
        for key in a.settings.split(","):
            knobs = SETTINGS[key]
            before = load()
            text = run([whitted, "info", scene, "--predict"] + size + knobs)
            predicted = float(text.split()[1])
            actual = statistics.median(
                json.loads(run([whitted, "render", scene, "--stats"] + size + knobs))["render_ms"]
                for _ in range(a.runs))
            after = load()
            err = predicted / actual - 1.0
            errors.append(err)
            print("| %s | %s | %.1f | %.1f | %+.0f %% | %s / %s |" % (name, key, predicted, actual, 100 * err,
                                                                     before, after))
            sys.stdout.flush()
            record({"kind": "prediction", "scene": name, "settings": key, "width": a.width, "height": a.height,
                    "predicted_ms": predicted, "actual_ms": actual, "load_before": before, "load_after": after})
    print()
    print("| scene | budget ms | rung | predicted ms | actual ms | actual / budget | load before / after |")
    print("|---|---:|---|---:|---:|---:|---|")
    for scene in a.scenes or bench_scenes():
        name = os.path.basename(scene)
        for t in a.budgets.split(","):
            before = load()
            j = json.loads(run([whitted, "render", scene, "--stats", "--budget-ms", t] + size))
            after = load()
            ratio = j["render_ms"] / float(t)
            ratios.append(ratio)
            fits = "" if j["budget_fits"] else " (none fits)"
            if j.get("spp", j.get("rung_spp")) != j.get("rung_spp"):
                fits += ", filled to spp %d" % j["spp"]
            print("| %s | %s | %s%s | %.1f | %.1f | %.2f | %s / %s |" % (name, t, j["rung"], fits, j["predicted_ms"],
                                                                    j["render_ms"], ratio, before, after))
            sys.stdout.flush()
            record({"kind": "budget", "scene": name, "budget_ms": float(t), "rung": j["rung"], "spp": j.get("spp"),
                    "fits": j["budget_fits"], "predicted_ms": j["predicted_ms"], "actual_ms": j["render_ms"],
                    "width": a.width, "height": a.height, "load_before": before, "load_after": after})
    print()
    within = sum(abs(e) <= 0.25 for e in errors)
    kept = sum(r <= 1.25 for r in ratios)
    print("predictions within +-25 %%: %d of %d (median |error| %.0f %%); budgets kept (actual <= 1.25 T): %d of %d"
          % (within, len(errors), 100 * statistics.median(abs(e) for e in errors), kept, len(ratios)))


if __name__ == "__main__":
    main()
