#!/usr/bin/env bash
# render --time-range / --fps: the frames START + k/F < END, each written under the printf
# pattern of its number; a frame equals `render --time t` of its time bit for bit; the usage
# errors of the sequence flags. render --region: four rectangles equal the whole render bit
# for bit (beauty and depth; two with the wavefront kernel), and a region that does not fit
# is a usage error.
set -u
whitted="$1"; root="$2"
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
fail=0
scene="$root/scenes/gltf-anim/BoxAnimated/BoxAnimated.gltf"
common=(--width 48 --height 32 --no-progress --validation)

if ! "$whitted" render "$scene" "${common[@]}" --time-range 0.5:1.5 --fps 4 -o "$tmp/f_%03d.png" \
    --hdr "$tmp/f_%03d.pfm" >"$tmp/log" 2>&1; then
  echo "FAIL: the sequence failed:"; cat "$tmp/log"; exit 1
fi
got="$(cd "$tmp" && ls f_*.pfm | tr '\n' ' ')"
if [ "$got" != "f_000.pfm f_001.pfm f_002.pfm f_003.pfm " ]; then echo "FAIL: frames written: $got"; fail=1; fi
[ -s "$tmp/f_003.png" ] || { echo "FAIL: no f_003.png"; fail=1; }
# Frame 2 is time 0.5 + 2/4 = 1.0.
"$whitted" render "$scene" "${common[@]}" --time 1.0 --hdr "$tmp/single.pfm" || fail=1
cmp -s "$tmp/single.pfm" "$tmp/f_002.pfm" || { echo "FAIL: frame 2 differs from render --time 1.0"; fail=1; }

# A pose that refits the top level over a still world uploads the top level and its records
# alone (Bvh::changedNodes): BoxAnimated's two moving nodes, 3 nodes and the lights.
"$whitted" render "$scene" "${common[@]}" --time-range 0:1 --fps 4 -o "$tmp/u_%d.png" --stats 2>/dev/null |
  python3 -c '
import json, sys
f = [json.loads(l) for l in sys.stdin if l.startswith("{")]
b = [x["upload_bytes"] for x in f]
print("upload bytes per frame:", b)
sys.exit(0 if len(b) == 4 and all(0 < x <= 3 * 112 + 256 < b[0] for x in b[1:]) else "FAIL: a refit uploads more than the top level")
' || fail=1

expect_usage() {  # expect_usage TEXT ARGS...: exit 2 and TEXT on stderr
  local text="$1"; shift
  local err rc
  err="$("$whitted" render "$scene" "$@" 2>&1 >/dev/null)"; rc=$?
  if [ "$rc" -ne 2 ] || ! grep -qF -- "$text" <<<"$err"; then
    echo "FAIL: render $* -> exit $rc, stderr: $err (want exit 2 and '$text')"; fail=1
  fi
}
expect_usage "needs the frame number in every output name" --time-range 0:1 --fps 4 -o "$tmp/x.png"
expect_usage "--fps needs --time-range" --fps 4 -o "$tmp/x.png"
expect_usage "END must be after START" --time-range 2:1 --fps 4 -o "$tmp/x_%d.png"
expect_usage "needs --fps" --time-range 0:1 -o "$tmp/x_%d.png"
expect_usage "a frame pattern takes %d" --time-range 0:1 --fps 2 -o "$tmp/x_%s.png"
expect_usage "one frame number" --time-range 0:1 --fps 2 -o "$tmp/x_%d_%d.png"
expect_usage "must satisfy 0 <= X0 < X1 <= width" --width 48 --height 32 --region 0,0,49,10 -o "$tmp/x.png"
expect_usage "expected X0,Y0,X1,Y1" --region 1,2,3 -o "$tmp/x.png"
[ -e "$tmp/x.png" ] && { echo "FAIL: a refused render wrote $tmp/x.png"; fail=1; }

# Regions: the default scene at 2 spp in tiles of 32, four rectangles that cut across tiles.
scene="$root/scenes/default.json"
args=(--width 100 --height 60 --spp 2 --tile 32 --no-progress --validation)
"$whitted" render "$scene" "${args[@]}" --hdr "$tmp/whole.pfm" --depth "$tmp/whole_d.pfm" || fail=1
parts=() dparts=()
for r in 0,0,57,23 57,0,100,23 0,23,57,60 57,23,100,60; do
  IFS=, read -r x0 y0 _ _ <<<"$r"
  "$whitted" render "$scene" "${args[@]}" --region "$r" --hdr "$tmp/p_${x0}_${y0}.pfm" \
    --depth "$tmp/d_${x0}_${y0}.pfm" || fail=1
  parts+=("$tmp/p_${x0}_${y0}.pfm:$x0:$y0"); dparts+=("$tmp/d_${x0}_${y0}.pfm:$x0:$y0")
done
python3 "$root/tools/pfm_tiles_check.py" "$tmp/whole.pfm" "${parts[@]}" || fail=1
python3 "$root/tools/pfm_tiles_check.py" "$tmp/whole_d.pfm" "${dparts[@]}" || fail=1
# The wavefront kernel's regions compose as well (its radiance is summed in fixed point).
"$whitted" render "$scene" "${args[@]}" --kernel wavefront --hdr "$tmp/wwhole.pfm" || fail=1
"$whitted" render "$scene" "${args[@]}" --kernel wavefront --region 0,0,57,60 --hdr "$tmp/wl.pfm" || fail=1
"$whitted" render "$scene" "${args[@]}" --kernel wavefront --region 57,0,100,60 --hdr "$tmp/wr.pfm" || fail=1
python3 "$root/tools/pfm_tiles_check.py" "$tmp/wwhole.pfm" "$tmp/wl.pfm:0:0" "$tmp/wr.pfm:57:0" || fail=1
[ "$fail" = 0 ] && echo "sequence frames, patterns and errors; four regions equal the whole render bit for bit"
exit "$fail"
