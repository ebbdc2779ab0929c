#!/usr/bin/env bash
# A scene of spheres alone goes to the device as 16-byte GpuSphere texels with its materials by
# runs (gpu_types.h, kFeatureCompactSpheres; issue 28). Its images must equal, value for value,
# those of the same scene in 48-byte GpuPrim records (WHITTED_SPHERE_LAYOUT=full): glass inside
# glass (the objects are the spheres' leaf-order indices), a camera inside a glass ball, both
# kernels, texel views and buffer addresses. `info` must report the compact layout and its bytes.
set -u
whitted="$1"; root="$2"
scene="$root/tests/scenes/spheres_glass.json"
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
fail=0
render() {  # NAME ARGS...: the HDR image of the compact and of the full layout
  local name="$1"; shift
  "$whitted" render "$scene" --width 96 --height 72 --hdr "$tmp/$name.compact.pfm" --no-progress --validation "$@" || fail=1
  WHITTED_SPHERE_LAYOUT=full "$whitted" render "$scene" --width 96 --height 72 --hdr "$tmp/$name.full.pfm" \
    --no-progress --validation "$@" || fail=1
  cmp -s "$tmp/$name.compact.pfm" "$tmp/$name.full.pfm" || { echo "FAIL: $name: the layouts' images differ"; fail=1; }
}
render mega
render wavefront --kernel wavefront
render inside --from -3.2,0.7,1.05 --at 0,1,0
WHITTED_SCENE_ACCESS=address render address
"$whitted" info "$scene" > "$tmp/info.json" || fail=1
python3 - "$tmp/info.json" <<'PY' || fail=1
import json, sys
j = json.load(open(sys.argv[1]))
compact = 1 << 24  # gpu_types.h, kFeatureCompactSpheres
n = j["spheres"]
if not j["features"] & compact: sys.exit("FAIL: info: a scene of spheres alone is not compact")
# 16 bytes a sphere, then the runs (a count record and one run per change of material).
runs = j["prim_bytes"] / 16 - n - 1
if not (j["prim_bytes"] % 16 == 0 and 1 <= runs <= n):
    sys.exit("FAIL: info: prim_bytes %d for %d compact spheres" % (j["prim_bytes"], n))
print("compact: %d spheres, %d runs, %d primitive bytes" % (n, runs, j["prim_bytes"]))
PY
# Triangles keep the GpuPrim records.
"$whitted" info "$root/scenes/spd/tetra_s1.nff" | python3 -c "
import json, sys; j = json.load(sys.stdin)
sys.exit('FAIL: a scene with triangles is compact' if j['features'] & (1 << 24) else 0)" || fail=1
[ "$fail" = 0 ] && echo "compact spheres: the layouts agree"
exit "$fail"
