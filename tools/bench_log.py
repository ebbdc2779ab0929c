#!/usr/bin/env python3
"""The benchmark log, docs/bench/log.jsonl: one JSON line per scene of every `whitted bench` run.

usage: tools/bench_log.py record --run ID [--note TEXT] [--config ARGS] [--log LOG] -- WHITTED bench ARGS...
       tools/bench_log.py append --run ID [--load L] [--command CMD] [--note TEXT] BENCH.jsonl [LOG]
       tools/bench_log.py runs [LOG]

A line holds the run's provenance and the bench's figures:
    run      the run's name (runs are kept in the order they were appended)
    date     YYYY-MM-DD (UTC)          commit   the measured commit (git rev-parse --short HEAD)
    machine  CPU model, cores, OS      driver   the Vulkan device and the Mesa version
    load     the load average over the run ("1.3-1.9": the 1-minute figure before and after)
    command  how it was run            note     anything else (optional)
    config   the bench arguments of a sweep point (tools/bench_experiments.sh; optional)
    scenes   the folder the scene path is relative to: "scenes" (this repository's) or
             "$WHITTED_SCENES" (the sample scenes, tools/scenes-dir.sh)
    scene    the scene's path relative to that folder
    figures  the bench's JSON line, less its scene name, path and device
`record` runs the bench command with `--json` to a temporary file, reads the load average before
and after it and appends the run to docs/bench/log.jsonl (several `record` calls may add to one
run: tools/bench_experiments.sh adds each sweep point with its --config). `append` turns each
line of BENCH.jsonl (written by `whitted bench --json`) into log lines.
No line holds an absolute path (tests/cli/no_machine_paths.sh checks the committed files).
tools/bench_table.py and tools/bench_plot.py read a run back with rows().
"""
import datetime
import json
import os
import pathlib
import platform
import shlex
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parent.parent
LOG = ROOT / "docs" / "bench" / "log.jsonl"
DROPPED = ("scene", "path", "device")


def entry(bench, *, run, date, commit, machine, driver, load, command, scenes, scene, note=None):
    """One log line from one of the bench's JSON lines and the run's provenance."""
    e = {"run": run, "date": date, "commit": commit, "machine": machine, "driver": driver,
         "load": load, "command": command}
    if note:
        e["note"] = note
    if "config" in bench:
        e["config"] = bench["config"]
    e["scenes"], e["scene"] = scenes, scene
    e["figures"] = {k: v for k, v in bench.items() if k not in DROPPED + ("config",)}
    return e


def scene_ref(path, samples):
    """(scenes, relative path) of a scene file: under the repository's scenes/ or under the
    sample-scene folder SAMPLES."""
    p = pathlib.Path(path).resolve()
    for scenes, base in (("scenes", ROOT / "scenes"), ("$WHITTED_SCENES", samples)):
        if p.is_relative_to(base):
            return scenes, p.relative_to(base).as_posix()
    sys.exit(f"bench_log: {path} is in neither scenes/ nor the sample scenes ({samples})")


def read(log=LOG):
    with open(log) as f:
        return [json.loads(line) for line in f if line.strip()]


def rows(log=LOG, run=None):
    """The figures of one run (the last one appended when RUN is None), each with its scene's
    file name as "scene" and its sweep point as "config", as the bench printed them."""
    lines = read(log)
    if not lines:
        sys.exit(f"bench_log: {log} is empty")
    run = run or lines[-1]["run"]
    out = [dict(e["figures"], scene=os.path.basename(e["scene"]), config=e.get("config", ""))
           for e in lines if e["run"] == run]
    if not out:
        sys.exit(f"bench_log: no run '{run}' in {log} (tools/bench_log.py runs lists them)")
    return out


def machine():
    model = "unknown CPU"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    osname = platform.system()
    try:
        osname = platform.freedesktop_os_release().get("PRETTY_NAME", osname)
    except OSError:
        pass
    return f"{model}, {os.cpu_count()} cores, {osname}"


def mesa_version():
    try:
        out = subprocess.run(["dpkg-query", "-W", "-f=${Version}", "mesa-vulkan-drivers"],
                             capture_output=True, text=True, check=True).stdout
        return f"Mesa {out.split('-')[0]}" if out else ""
    except (OSError, subprocess.CalledProcessError):
        return ""


def commit():
    return subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"],
                          capture_output=True, text=True, check=True).stdout.strip()


def options(args, names):
    """The --NAME VALUE pairs of NAMES from ARGS and what is left (everything after `--` too)."""
    opts, rest = dict.fromkeys(names), []
    while args:
        a = args.pop(0)
        if a == "--":
            return opts, rest + args
        if a in opts and args:
            opts[a] = args.pop(0)
        else:
            rest.append(a)
    return opts, rest


def samples_dir():
    samples = os.environ.get("WHITTED_SCENES", "../shared/scenes")
    return pathlib.Path(samples if os.path.isabs(samples) else ROOT / samples).resolve()


def shown_arg(arg):
    """A command-line argument as the log shows it: a path in the sample scenes as
    $WHITTED_SCENES/..., any other absolute path relative to the repository."""
    if not os.path.isabs(arg):
        return arg
    p = pathlib.Path(arg).resolve()
    if p.is_relative_to(samples_dir()):
        return "$WHITTED_SCENES/" + p.relative_to(samples_dir()).as_posix()
    return os.path.relpath(p, ROOT)


def loadavg():
    with open("/proc/loadavg") as f:
        return float(f.read().split()[0])


def record(args):
    opts, cmd = options(args, ("--run", "--note", "--config", "--log"))
    if not opts["--run"] or not cmd:
        sys.exit(__doc__.strip().splitlines()[2])
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "bench.jsonl")
        before = loadavg()
        bench = subprocess.run(cmd + ["--json", out], check=False)
        if bench.returncode != 0:
            sys.exit(f"bench_log: the bench failed (exit {bench.returncode}); nothing logged")
        after = loadavg()
        if opts["--config"] is not None:
            lines = [dict(b, config=opts["--config"]) for b in read(out)]
            with open(out, "w") as f:
                f.writelines(json.dumps(b) + "\n" for b in lines)
        shown = " ".join(shlex.quote(shown_arg(a)) for a in cmd)
        lo, hi = sorted((before, after))
        append(["--run", opts["--run"], "--load", f"{lo:.1f}-{hi:.1f}", "--command", shown,
                *(["--note", opts["--note"]] if opts["--note"] else []), out, opts["--log"] or str(LOG)],
               grow=True)


def append(args, grow=False):
    opts, files = options(args, ("--load", "--command", "--note", "--run"))
    if not opts["--run"] or len(files) not in (1, 2):
        sys.exit(__doc__.strip().splitlines()[3])
    log = pathlib.Path(files[1]) if len(files) == 2 else LOG
    if not grow and log.exists() and any(e["run"] == opts["--run"] for e in read(log)):
        sys.exit(f"bench_log: {log} already has a run '{opts['--run']}'")
    samples = samples_dir()
    date = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d")
    mesa = mesa_version()
    out = []
    for bench in read(files[0]):
        scenes, scene = scene_ref(bench["path"], samples)
        driver = ", ".join(x for x in (mesa, bench.get("device", "")) if x)
        out.append(entry(bench, run=opts["--run"], date=date, commit=commit(), machine=machine(),
                         driver=driver, load=opts["--load"], command=opts["--command"] or "",
                         note=opts["--note"], scenes=scenes, scene=scene))
    with open(log, "a") as f:
        for e in out:
            f.write(json.dumps(e, separators=(",", ":")) + "\n")
    print(f"bench_log: {len(out)} line(s) of run '{opts['--run']}' appended to {log}")


def main():
    args = sys.argv[1:]
    if args[:1] == ["record"]:
        record(args[1:])
    elif args[:1] == ["append"]:
        append(args[1:])
    elif args[:1] == ["runs"] and len(args) <= 2:
        seen = {}
        for e in read(args[1] if len(args) == 2 else LOG):
            seen.setdefault(e["run"], [e, 0])[1] += 1
        for run, (e, n) in seen.items():
            print(f"{run}  {e['date']}  {e['commit']}  load {e['load']}  {n} scene(s)")
    else:
        sys.exit("\n".join(__doc__.strip().splitlines()[2:5]))


if __name__ == "__main__":
    main()
