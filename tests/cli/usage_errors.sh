#!/usr/bin/env bash
# Bad flags are usage errors: exit code 2 and a one-line message naming the flag.
set -u
whitted="$1"; root="$2"
fail=0
expect() {  # expect CODE PATTERN ARGS...
  local code="$1" pattern="$2"; shift 2
  local err; err="$("$whitted" "$@" 2>&1 >/dev/null)"; local rc=$?
  if [ "$rc" -ne "$code" ] || ! grep -q -- "$pattern" <<<"$err"; then
    echo "FAIL: whitted $* -> exit $rc, stderr: $err (want exit $code matching '$pattern')"
    fail=1
  fi
}
scene="$root/scenes/default.json"
expect 2 "unknown option --bogus" render "$scene" -o /tmp/x.png --bogus 1
expect 2 "\-\-spp" render "$scene" -o /tmp/x.png --spp 0
expect 2 "\-\-spp" render "$scene" -o /tmp/x.png --spp 99999
expect 2 "\-\-spp" render "$scene" -o /tmp/x.png --spp abc
expect 2 "\-\-max-depth" render "$scene" -o /tmp/x.png --max-depth 17
expect 2 "\-\-min-weight" render "$scene" -o /tmp/x.png --min-weight -0.5
expect 2 "\-\-shadows" render "$scene" -o /tmp/x.png --shadows fuzzy
expect 2 "\-\-ambient" render "$scene" -o /tmp/x.png --ambient sunny
expect 2 "\-\-fov" render "$scene" -o /tmp/x.png --fov 180
expect 2 "\-\-from" render "$scene" -o /tmp/x.png --from 1,2
expect 2 "\-\-width" render "$scene" -o /tmp/x.png --width
expect 2 "\-\-scene" render "$scene" -o /tmp/x.png --scene ""
expect 2 "\-\-scene" render "$scene" -o /tmp/x.png --scene 99999999999
expect 2 "\-\-camera" render "$scene" -o /tmp/x.png --camera ""
expect 2 "\-\-camera" view "$scene" --camera
expect 2 "\-\-background" render "$scene" -o /tmp/x.png --background 1,2
expect 2 "\-\-background" render "$scene" -o /tmp/x.png --background -1,0,0
expect 2 "\-\-background" render "$scene" -o /tmp/x.png --background blue
expect 2 "\-\-background" view "$scene" --background nan,0,0
expect 2 "\-\-light-radius" render "$scene" -o /tmp/x.png --light-radius -0.5
expect 2 "\-\-light-radius" render "$scene" -o /tmp/x.png --light-radius inf
expect 2 "\-\-light-radius" render "$scene" -o /tmp/x.png --light-radius abc
expect 2 "\-\-light-radius" view "$scene" --light-radius
expect 2 "SCENE is required" render -o /tmp/x.png
expect 2 "SCENE is required" bench --runs 1
expect 2 "expected a .png" render "$scene" -o /tmp/x.jpg
expect 2 "unknown option --bogus" view "$scene" --bogus
expect 2 "unexpected argument 'extra.json'" render "$scene" extra.json -o /tmp/x.png
expect 2 "\-\-spp: info takes the render knobs only with --predict" info "$scene" --spp 4
expect 2 "unknown option --width" selfcheck --width 4
expect 2 "\-\-frames" view "$scene" --frames 1.5
expect 2 "\-\-vsync" view "$scene" --vsync maybe
expect 2 "\-\-scale" view "$scene" --scale 2
expect 2 "\-\-runs" bench "$scene" --runs 0
expect 2 "\-\-kernel: expected mega or wavefront" bench "$scene" --kernel prod
expect 2 "\-\-workgroup" bench "$scene" --workgroup 64x64
expect 2 "unknown option --trace-kernel" bench "$scene" --trace-kernel prod
expect 2 "\-\-bins" tradeoff "$scene" --bvh --bins 2,0
expect 2 "\-\-splits" tradeoff "$scene" --bvh --splits 0,5
expect 2 "\-\-bvh-splits" render "$scene" --bvh-splits -1
expect 2 "\-\-ref-min-weight" tradeoff "$scene" --ref-min-weight 2
expect 2 "\-\-budget-ms" render "$scene" --stats --budget-ms 0
expect 2 "\-\-budget-ms" render "$scene" --stats --budget-ms abc
expect 2 "\-\-budget-ms" render "$scene" --stats --budget-ms
expect 2 "\-\-quality" render "$scene" --stats --quality ultra
expect 2 "\-\-budget-ms and --quality: give one or the other" render "$scene" --stats --budget-ms 50 --quality draft
expect 2 "\-\-spp: set by --quality" render "$scene" --stats --quality draft --spp 4
expect 2 "\-\-ambient: set by --budget-ms" render "$scene" --stats --budget-ms 50 --ambient exact
expect 2 "\-\-max-depth: info takes the render knobs only with --predict" info "$scene" --max-depth 2
expect 2 "unknown option --budget-ms" info "$scene" --predict --budget-ms 5
expect 2 "\-\-target-fps" view "$scene" --target-fps -1
expect 2 "\-\-orbit" view "$scene" --orbit fast
expect 2 "\-\-until-reference needs" view "$scene" --until-reference --target-fps 0
expect 2 "\-\-until-reference needs" view "$scene" --until-reference --orbit 30
expect 2 "unknown command 'frobnicate'" frobnicate
expect 2 "unknown option --bogus" --bogus
expect 2 "Usage" 
if [ "$fail" -ne 0 ]; then exit 1; fi
echo "usage errors: all cases exit 2 naming the flag"
