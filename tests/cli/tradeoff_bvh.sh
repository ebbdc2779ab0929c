#!/usr/bin/env bash
# `whitted tradeoff --bvh` over bins x leaves x spatial splits on a small scene: one CSV row per
# setting, the splits and references columns filled, the images of every setting the same
# (a split triangle is referenced whole, so no hit changes), and more references with splits.
set -u
whitted="$1"; root="$2"
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
scene="$root/scenes/glass.json"
if ! "$whitted" tradeoff --bvh "$scene" --width 40 --height 30 --bins 4,16 --leaves 4 --splits 0,1 --runs 1 \
    --warmup 0 --build-runs 1 --out "$tmp" >"$tmp/log" 2>&1; then
  echo "FAIL: tradeoff --bvh failed:"; cat "$tmp/log"; exit 1
fi
csv="$tmp/bvh_glass.csv"
[ -f "$csv" ] || { echo "FAIL: no $csv"; exit 1; }
python3 - "$csv" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
assert len(rows) == 4, f"{len(rows)} rows, want 4"
assert sorted({float(r["splits"]) for r in rows}) == [0.0, 1.0], rows
for r in rows:
    assert float(r["rmse_vs_first"]) == 0.0, f"setting {r} changed the image"
plain = {r["bins"]: int(r["references"]) for r in rows if float(r["splits"]) == 0.0}
split = {r["bins"]: int(r["references"]) for r in rows if float(r["splits"]) == 1.0}
for b in plain:
    assert split[b] > plain[b], f"bins {b}: {split[b]} references with splits, {plain[b]} without"
print("tradeoff --bvh: 4 settings, same image, spatial splits add references")
PY
