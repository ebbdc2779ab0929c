#!/usr/bin/env bash
# Issue 29's command line: `info --predict`, `render --budget-ms` and `render --quality` (their
# usage errors are cases of usage_errors.sh). A prediction prints its parts and caches the model
# (a second process reads it instead of running pilots; a corrupt file is measured again); a
# budget below every rung renders the cheapest and says so; --stats names the rung with its
# predicted and actual times. Not a timing test: no figure is compared with a bound.
set -u
whitted="$1"; root="$2"
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
export WHITTED_CACHE="$tmp/cache"
scene="$root/scenes/default.json"
size=(--width 48 --height 32)
fail=0
# A prediction: the total, one line per part, a model file; then the same from the cache.
out="$("$whitted" info "$scene" --predict "${size[@]}" --shadows hard 2>&1)"; rc=$?
if [ "$rc" -ne 0 ] || ! grep -q "^predicted [0-9.]* ms: " <<<"$out"; then
  echo "FAIL: info --predict -> exit $rc: $out"; fail=1
fi
for part in submissions "primary rays" "shadow rays" "secondary rays" "sky rays"; do
  grep -qE "^  $part +[0-9]+ x +[0-9.]+ ms = +[0-9.]+ ms$" <<<"$out" || { echo "FAIL: no '$part' line in: $out"; fail=1; }
done
grep -q "measured now" <<<"$out" || { echo "FAIL: the first prediction ran no pilot: $out"; fail=1; }
model="$(ls "$WHITTED_CACHE"/cost/*.json 2>/dev/null | head -1)"
[ -s "$model" ] || { echo "FAIL: no cost model in $WHITTED_CACHE/cost"; fail=1; }
again="$("$whitted" info "$scene" --predict "${size[@]}" --shadows hard --spp 4 2>&1)"
grep -q "from the cache" <<<"$again" || { echo "FAIL: spp 4 of a cached variant ran pilots: $again"; fail=1; }
first="$(sed -n 's/^predicted \([0-9.]*\) ms.*/\1/p' <<<"$out")"
four="$(sed -n 's/^predicted \([0-9.]*\) ms.*/\1/p' <<<"$again")"
python3 -c "import sys; a, b = float(sys.argv[1]), float(sys.argv[2]); sys.exit(0 if b > 2 * a else 1)" "$first" "$four" ||
  { echo "FAIL: spp 4 predicted $four ms, not above twice spp 1's $first ms"; fail=1; }
echo "not json" >"$model"
out="$("$whitted" info "$scene" --predict "${size[@]}" --shadows hard 2>&1)"; rc=$?
if [ "$rc" -ne 0 ] || ! grep -q "measured now" <<<"$out"; then
  echo "FAIL: a corrupt model was not measured again -> exit $rc: $out"; fail=1
fi

# A budget below every rung: the cheapest rung, said on stderr, and the stats name it.
stats="$("$whitted" render "$scene" "${size[@]}" --budget-ms 0.001 --stats 2>"$tmp/err")"; rc=$?
if [ "$rc" -ne 0 ] || ! grep -q "no rung is predicted to fit" "$tmp/err"; then
  echo "FAIL: render --budget-ms 0.001 -> exit $rc, stderr: $(cat "$tmp/err")"; fail=1
fi
python3 - "$stats" <<'EOF' || fail=1
import json, sys
j = json.loads(sys.argv[1])
ok = j.get("budget_fits") is False and j.get("budget_ms") == 0.001 and j.get("predicted_ms", 0) > 0 \
    and j.get("render_ms", 0) > 0 and isinstance(j.get("rung"), str) and j["rung"]
if not ok:
    print("FAIL: render --budget-ms 0.001 --stats:", sys.argv[1]); sys.exit(1)
EOF
# A named rung.
stats="$("$whitted" render "$scene" "${size[@]}" --quality draft --stats -o "$tmp/draft.png" 2>&1)"; rc=$?
if [ "$rc" -ne 0 ] || ! grep -q '"rung": *"draft"' <<<"$stats" || [ ! -s "$tmp/draft.png" ]; then
  echo "FAIL: render --quality draft -> exit $rc: $stats"; fail=1
fi
# The ladder in the trade-off study: its rungs (but the reference) are points of group "ladder",
# none on the sweep's front, each beside the sweep's best error within its time.
if "$whitted" tradeoff "$root/scenes/tradeoff_ambient.json" --width 16 --height 12 --runs 1 --warmup 0 \
    --only ladder --ref-spp 1 --ref-light-samples 1 --ref-ambient-samples 1 --no-ref-check \
    --cache "$tmp/refs" --out "$tmp/trade" 2>"$tmp/trade.err"; then
  python3 - "$tmp/trade/tradeoff_ambient.json" <<'EOF' || fail=1
import json, sys
j = json.load(open(sys.argv[1]))
rungs = [p for p in j["points"] if p["group"] == "ladder"]
names = [p["name"] for p in rungs]
problems = []
if len(rungs) < 4 or "ladder: interactive" not in names or "ladder: final" not in names:
    problems.append("rungs %s" % names)
if any(p["pareto"] for p in rungs):
    problems.append("a rung on the front")
if [l["name"] for l in j.get("ladder", [])] != names:
    problems.append("ladder table %s" % j.get("ladder"))
for l in j.get("ladder", []):
    if not (l["ratio"] == -1 or l["ratio"] > 0) or l["rmse"] <= 0:
        problems.append("entry %s" % l)
if problems:
    print("FAIL: tradeoff --only ladder:", "; ".join(problems)); sys.exit(1)
EOF
else
  echo "FAIL: tradeoff --only ladder: $(cat "$tmp/trade.err")"; fail=1
fi
if [ "$fail" -ne 0 ]; then exit 1; fi
echo "budget: predictions with their parts, the model's cache, the cheapest rung, the ladder in tradeoff"
