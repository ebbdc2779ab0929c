#!/usr/bin/env bash
# tools/tradeoff_plot.py and tools/bench_plot.py on the committed tables and the benchmark log:
# each writes a PNG and an SVG (with text in it), --markdown still prints the table, and
# tools/bench_table.py prints a run of the log. Skipped (exit 0, with a
# message) when matplotlib is not installed (Debian package python3-matplotlib).
set -u
root="$2"
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
if ! python3 -c 'import matplotlib' 2>/dev/null && ! /usr/bin/python3 -c 'import matplotlib' 2>/dev/null; then
  echo "matplotlib is not installed (python3-matplotlib): plot scripts not tested"; exit 0
fi
fail=0
check() {  # check FILE...: each exists and is a PNG or an SVG
  for f in "$@"; do
    case "$f" in
      *.png) [ "$(head -c 4 "$f" 2>/dev/null | od -An -c | tr -d ' \n')" = "211PNG" ] ||
               { echo "FAIL: $f is not a PNG file"; fail=1; } ;;
      *.svg) grep -q "<svg" "$f" 2>/dev/null && grep -q "<text" "$f" ||
               { echo "FAIL: $f is not an SVG file with text"; fail=1; } ;;
    esac
  done
}
cp "$root/docs/tradeoff/glass.json" "$root/docs/tradeoff/bvh_teapot_s24.json" "$tmp/"
out="$(python3 "$root/tools/tradeoff_plot.py" "$tmp/glass.json" "$tmp/bvh_teapot_s24.json" 2>&1)" ||
  { echo "FAIL: tradeoff_plot.py: $out"; fail=1; }
check "$tmp/glass.png" "$tmp/glass.svg" "$tmp/bvh_teapot_s24.png" "$tmp/bvh_teapot_s24.svg"
out="$(python3 "$root/tools/tradeoff_plot.py" "$tmp/glass.json" -o "$tmp/named.svg" 2>&1)" ||
  { echo "FAIL: tradeoff_plot.py -o: $out"; fail=1; }
check "$tmp/named.png" "$tmp/named.svg"
python3 "$root/tools/tradeoff_plot.py" --markdown "$tmp/glass.json" | grep -q "^| paper default |" ||
  { echo "FAIL: tradeoff_plot.py --markdown prints no table"; fail=1; }
out="$(python3 "$root/tools/bench_plot.py" 2026-12-14-scaling "$tmp/scaling.svg" 2>&1)" ||
  { echo "FAIL: bench_plot.py: $out"; fail=1; }
check "$tmp/scaling.png" "$tmp/scaling.svg"
out="$(python3 "$root/tools/scaling_plot.py" "$root/docs/scaling/clouds-2026-12-25.md" "$tmp/clouds.svg" \
  --embree-spheres 1e6:250,1e7:2900 2>&1)" || { echo "FAIL: scaling_plot.py: $out"; fail=1; }
check "$tmp/clouds.png" "$tmp/clouds.svg"
python3 "$root/tools/bench_table.py" --run 2026-12-23f2 | grep -q '^| Sponza.gltf | 262,087 |' ||
  { echo "FAIL: bench_table.py prints no row for Sponza of the run 2026-12-23f2"; fail=1; }
leftover="$(find "$tmp" -name '*.tmp*')"
[ -z "$leftover" ] || { echo "FAIL: temporary files left: $leftover"; fail=1; }
if [ "$fail" -ne 0 ]; then exit 1; fi
echo "plot scripts: PNG and SVG written for the tradeoff, BVH, bench-scaling and cloud-scaling plots"
