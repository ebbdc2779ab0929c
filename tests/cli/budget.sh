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
    and j.get("render_ms", 0) > 0 and isinstance(j.get("rung"), str) and j["rung"].startswith("preview")
# The scene's estimate, which shaped the cheap rungs (budget/estimate.h), measured with them.
e = j.get("estimate", {})
ok = ok and all(e.get(k, -1) >= 0 for k in ("exact_mse", "constant_mse", "ray_variance", "pixel_mse",
                                              "ray_cost", "cutoff_mse", "cutoff_cost", "depth_mse"))
ok = ok and e["ray_variance"] > 0 and e["pixel_mse"] > 0  # default.json: a sky and edges
if not ok:
    print("FAIL: render --budget-ms 0.001 --stats:", sys.argv[1]); sys.exit(1)
EOF
"$whitted" info "$scene" --predict "${size[@]}" 2>&1 | grep -q "^  the cheap rungs' shortcuts" ||
  { echo "FAIL: info --predict does not print the scene's estimate"; fail=1; }
# A budget between rungs is spent on samples per pixel: the rung's spp raised while the
# prediction fits, so that the predicted time is above half the budget (the rungs' spp step 4x,
# and each rung is dearer than the one below, so without the fill it could be a quarter).
draft="$("$whitted" info "$scene" --predict "${size[@]}" --spp 1 --max-depth 8 --min-weight 0.3 --shadows hard \
  --ambient exact 2>&1 | sed -n 's/^predicted \([0-9.]*\) ms.*/\1/p')"
budget="$(python3 -c "import sys; print(round(6 * float(sys.argv[1]), 3))" "${draft:-0}")"
stats="$("$whitted" render "$scene" "${size[@]}" --budget-ms "$budget" --stats 2>&1)"; rc=$?
python3 - "$stats" "$budget" "$rc" <<'EOF' || fail=1
import json, sys
try:
    j = json.loads(sys.argv[1])
except ValueError:
    print("FAIL: render --budget-ms %s -> exit %s: %s" % (sys.argv[2], sys.argv[3], sys.argv[1])); sys.exit(1)
b = float(sys.argv[2])
ok = j["budget_fits"] and j["spp"] >= j["rung_spp"] >= 1 and b / 2 < j["predicted_ms"] <= b
if not ok or j["rung"] == "reference":
    print("FAIL: render --budget-ms %g (6x the draft's prediction) --stats: %s" % (b, sys.argv[1])); sys.exit(1)
EOF
# A named rung.
stats="$("$whitted" render "$scene" "${size[@]}" --quality draft --stats -o "$tmp/draft.png" 2>&1)"; rc=$?
if [ "$rc" -ne 0 ] || ! grep -q '"rung": *"draft"' <<<"$stats" || [ ! -s "$tmp/draft.png" ]; then
  echo "FAIL: render --quality draft -> exit $rc: $stats"; fail=1
fi
# The ladder in the trade-off study: its rungs (but the reference) are points of group "ladder",
# none on the sweep's front, each beside the sweep's best error within its time.
if "$whitted" tradeoff "$root/scenes/tradeoff_ambient.json" --width 16 --height 12 --runs 1 --warmup 0 \
    --only ladder --ref-spp 1 --ref-light-samples 1 --ref-ambient-samples 1 --no-ref-check --budgets auto \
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
# --budgets auto: 1.25x, 2.5x and 4x the paper default's time (the only sweep point kept here
# besides the rungs), each with the choice, its time and error, and the sweep's best within it.
budgets = j.get("budgets", [])
paper = [p["gpu_ms"] for p in j["points"] if p["group"] == "default"]
if len(budgets) != 3 or not paper or abs(budgets[-1]["budget_ms"] / paper[0] - 4) > 1e-3:
    problems.append("budgets %s" % budgets)
for b in budgets:
    if not (b["gpu_ms"] > 0 and b["rmse"] > 0 and b["spp"] >= 1 and isinstance(b["kept"], bool)
            and (b["ratio"] == -1 or b["ratio"] > 0) and b["rung"]):
        problems.append("budget entry %s" % b)
if problems:
    print("FAIL: tradeoff --only ladder:", "; ".join(problems)); sys.exit(1)
EOF
else
  echo "FAIL: tradeoff --only ladder: $(cat "$tmp/trade.err")"; fail=1
fi
if [ "$fail" -ne 0 ]; then exit 1; fi
echo "budget: predictions with their parts, the model's cache, the cheapest rung, a budget filled with samples, the ladder and budgets in tradeoff"
