#!/usr/bin/env bash
# Animation against an independent sampler: `whitted render FILE --time T` equals a render of
# the file posed at T and saved static by tools/gltf_pose.py (its own STEP / LINEAR / slerp /
# CUBICSPLINE code), at 60 dB or more on the beauty image and the depth AOV, for the Khronos
# samples BoxAnimated and AnimatedTriangle and whitted's TRS, skin and morph scenes.
set -u
whitted="$1"; root="$2"
exec python3 "$root/tools/anim_check.py" "$whitted" --times 0.3,1.25 --size 48x32 --min-db 60 --whitted-args=--validation \
  "$root/scenes/anim/trs.gltf" "$root/scenes/anim/skin_morph.gltf" \
  "$root/scenes/gltf-anim/BoxAnimated/BoxAnimated.gltf" \
  "$root/scenes/gltf-anim/AnimatedTriangle/AnimatedTriangle.gltf"
