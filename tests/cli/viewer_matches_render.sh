#!/usr/bin/env bash
# The viewer's presented image equals the offscreen render: `whitted view` under a private Xvfb
# (window size = image size, scripted frames = complete 1-spp renders, screenshot read back
# from the swapchain image) against `whitted render` of the same scene, camera and settings.
# Both run under the validation layer, which fails them on any message. 8-bit channels may
# differ by 1 (GLSL vs C++ pow in the sRGB encoding), nothing more.
set -u
whitted="$1"; root="$2"
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
args=(--width 160 --height 120 --validation)
if ! "$root/tools/xvfb-run.sh" "$whitted" view "$root/scenes/default.json" "${args[@]}" --vsync off --frames 3 \
    --screenshot "$tmp/view.png" >"$tmp/view.log" 2>&1; then
  echo "FAIL: whitted view exited non-zero:"; cat "$tmp/view.log"; exit 1
fi
if ! "$whitted" render "$root/scenes/default.json" "${args[@]}" -o "$tmp/render.png" >"$tmp/render.log" 2>&1; then
  echo "FAIL: whitted render exited non-zero:"; cat "$tmp/render.log"; exit 1
fi
python3 "$root/tests/cli/pngdiff.py" "$tmp/view.png" "$tmp/render.png" 1 0.01 "viewer matches render"
