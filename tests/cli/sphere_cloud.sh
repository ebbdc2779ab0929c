#!/usr/bin/env bash
# tools/make_sphere_cloud.py writes the same bytes through numpy's arrays as through its plain
# loop (--loop), NFF and PLY, at three counts (one with a seed of its own);
# and the NFF and the PLY it writes load as the same spheres. Skipped (exit 0, with a message)
# where no python3 has numpy (Debian package python3-numpy).
set -u
whitted="$1"; root="$2"
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
py=""
for c in python3 /usr/bin/python3; do
  if "$c" -c 'import numpy' 2>/dev/null; then py="$c"; break; fi
done
[ -n "$py" ] || { echo "numpy is not installed (python3-numpy): the fast writer not tested"; exit 0; }
fail=0
for args in "1" "4097" "70001 --seed 7"; do
  set -- $args
  n="$1"; shift
  "$py" "$root/tools/make_sphere_cloud.py" "$n" "$@" --nff "$tmp/fast.nff" --ply "$tmp/fast.ply" &&
    "$py" "$root/tools/make_sphere_cloud.py" "$n" "$@" --loop --nff "$tmp/loop.nff" --ply "$tmp/loop.ply" ||
    { echo "FAIL: make_sphere_cloud.py $args failed"; fail=1; continue; }
  for f in nff ply; do
    cmp -s "$tmp/fast.$f" "$tmp/loop.$f" ||
      { echo "FAIL: $args: the numpy and loop ${f^^} files differ: $(cmp "$tmp/fast.$f" "$tmp/loop.$f" 2>&1)"; fail=1; }
  done
done
# The last pair: the NFF's spheres are the PLY's (their info lines name the same count).
for f in nff ply; do
  "$whitted" info "$tmp/fast.$f" > "$tmp/$f.json" 2>&1 || { echo "FAIL: info $f: $(cat "$tmp/$f.json")"; fail=1; }
done
grep -q '"spheres":70001' "$tmp/nff.json" && grep -q '"spheres":70001' "$tmp/ply.json" ||
  { echo "FAIL: the clouds do not hold 70001 spheres: $(cat "$tmp/nff.json") / $(cat "$tmp/ply.json")"; fail=1; }
[ "$fail" = 0 ] && echo "make_sphere_cloud.py: numpy and loop outputs identical (1, 4097, 70001 spheres)"
exit "$fail"
