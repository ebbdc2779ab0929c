#!/usr/bin/env bash
# Instances under a two-level BVH (--instances all: every drawing an instance; on: the meshes
# whose copies would be large) render what the same scene flattened into one tree
# (--instances off) renders, in both kernels (issue 27, docs/instances.md):
#   scenes/instances/instances.gltf (a hierarchy with non-uniform scales, 16 EXT_mesh_gpu_instancing
#   instances, two instances of a glass box, a mirrored node the loader flattens) and the Khronos
#   SimpleInstancing sample;
#   - camera rays and shadows (--max-depth 0): 100 dB or more (only rounding in the instances'
#     space differs);
#   - the whole ray tree, glass included: 90 dB or more, and at most 0.1 % of the values off by
#     more than 1e-3 (a ray that grazed a glass edge could take the other branch; measured: 130 dB
#     and none);
#   - the wavefront kernel equals the megakernel on the two-level tree (100 dB);
#   - a camera inside an instanced glass box starts inside its medium, as it does flattened;
#   - --stats names the tree ("two levels: ...") and stores the mesh once; `on` copies a still
#     scene's small meshes into the world's tree, and auto flattens a small still scene.
set -u
whitted="$1"; root="$2"
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
fail=0
render() {  # out.pfm scene args...
  local out="$1" scene="$2"; shift 2
  "$whitted" render "$scene" --width 96 --height 64 --hdr "$out" --no-progress --validation "$@" >/dev/null || {
    echo "FAIL: render $scene $*"; fail=1; }
}
compare() {  # a.pfm b.pfm min_db max_fraction what
  python3 - "$@" <<'PY' || fail=1
import math, struct, sys
def read(p):
    f = open(p, "rb"); f.readline(); w, h = map(int, f.readline().split()); f.readline()
    return struct.unpack("<%df" % (3 * w * h), f.read(12 * w * h))
a, b = read(sys.argv[1]), read(sys.argv[2])
min_db, max_frac, what = float(sys.argv[3]), float(sys.argv[4]), sys.argv[5]
mse = sum((x - y) ** 2 for x, y in zip(a, b)) / len(a)
peak = max(max(abs(x) for x in a), 1e-12)
db = math.inf if mse == 0 else 10 * math.log10(peak * peak / mse)
off = sum(1 for x, y in zip(a, b) if abs(x - y) > 1e-3) / len(a)
print("%s: %.1f dB, %.3f %% of values off by more than 1e-3" % (what, db, 100 * off))
if db < min_db or off > max_frac:
    sys.exit("FAIL: %s below %.0f dB or more than %.1f %% off" % (what, min_db, 100 * max_frac))
PY
}
scene="$root/scenes/instances/instances.gltf"
render "$tmp/d0_off.pfm" "$scene" --instances off --max-depth 0
render "$tmp/d0_on.pfm" "$scene" --instances all --max-depth 0
compare "$tmp/d0_off.pfm" "$tmp/d0_on.pfm" 100 0 "instances.gltf, depth 0"
render "$tmp/off.pfm" "$scene" --instances off
render "$tmp/on.pfm" "$scene" --instances all
compare "$tmp/off.pfm" "$tmp/on.pfm" 90 0.001 "instances.gltf"
render "$tmp/part.pfm" "$scene" --instances on
compare "$tmp/off.pfm" "$tmp/part.pfm" 90 0.001 "instances.gltf, meshes copied into the world's tree"
render "$tmp/wf.pfm" "$scene" --instances all --kernel wavefront
compare "$tmp/on.pfm" "$tmp/wf.pfm" 100 0 "instances.gltf, wavefront against megakernel"
# Inside the near glass box (translation 0.2 0.62 1.9, half-depth 0.2 along its own z).
inside=(--from 0.2,0.62,1.9 --at 0,0.5,-2)
render "$tmp/in_off.pfm" "$scene" --instances off "${inside[@]}"
render "$tmp/in_on.pfm" "$scene" --instances all "${inside[@]}"
compare "$tmp/in_off.pfm" "$tmp/in_on.pfm" 90 0.001 "camera inside an instanced glass box"
si="$root/scenes/gltf/SimpleInstancing/SimpleInstancing.glb"
render "$tmp/si_off.pfm" "$si" --instances off
render "$tmp/si_on.pfm" "$si" --instances all
compare "$tmp/si_off.pfm" "$tmp/si_on.pfm" 100 0 "SimpleInstancing"
levels() {  # scene args...: the "levels" of --stats
  "$whitted" render "$@" --width 32 --height 24 -o "$tmp/s.png" --stats --no-progress 2>&1 |
    grep -o '"primitives":[0-9]*,\|"levels":"[^"]*"' | tr -d '\n'
}
stats="$(levels "$si" --instances all)"
case "$stats" in
  '"primitives":12,"levels":"two levels: 125 instances'*) ;;
  *) echo "FAIL: SimpleInstancing --instances all --stats: $stats"; fail=1 ;;
esac
stats="$(levels "$si")"
case "$stats" in
  *'"levels":"one level, 125 instances flattened (auto: a still scene of 1500 triangles'*) ;;
  *) echo "FAIL: SimpleInstancing auto --stats: $stats"; fail=1 ;;
esac
# instances.gltf: `on` copies every mesh into the world's tree (drawn once, or its copies
# small: the top level holds the world alone); `all` keeps every drawing an instance.
stats="$(levels "$scene" --instances on)"
case "$stats" in
  *'"levels":"two levels: 0 instances, 1 bottom trees (--instances on, 21 of 21 instances copied into the world'*) ;;
  *) echo "FAIL: instances.gltf --instances on --stats: $stats"; fail=1 ;;
esac
stats="$(levels "$scene" --instances all)"
case "$stats" in
  *'"levels":"two levels: 21 instances, 5 bottom trees (--instances all)"') ;;
  *) echo "FAIL: instances.gltf --instances all --stats: $stats"; fail=1 ;;
esac
info="$("$whitted" info "$si" 2>&1)"
case "$info" in
  *'"triangles":1500,"stored_triangles":12,"instances":125,'*) ;;
  *) echo "FAIL: info: $info"; fail=1 ;;
esac
exit $fail
