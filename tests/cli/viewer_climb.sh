#!/usr/bin/env bash
# `view --until-reference` under a private Xvfb: with the camera still, the viewer climbs to the
# scene's reference rung, accumulating frame after frame, and exits once it is reached; its
# screenshot must be the image `render --quality reference` makes (the climb takes the same
# samples in the same order: docs/quality.md, "The viewer"), 8-bit channels differing by 1 at
# most (GLSL vs C++ pow in the sRGB encoding). At 40x24 on lavapipe, two reference renders with
# seeds 0 and 1 differ by 0.35 on average (at most 9), and the given knobs at 64 spp differ from
# the reference by 4.3 (at most 62): the old still frames (the given knobs, accumulating) or a
# climb that lost samples (too few resume rounds) fail. Both processes run under the
# validation layer, which fails them on any message.
set -u
whitted="$1"; root="$2"
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
export WHITTED_CACHE="$tmp/cache"
args=(--width 40 --height 24 --validation)
if ! "$root/tools/xvfb-run.sh" "$whitted" view "$root/scenes/default.json" "${args[@]}" --vsync off \
    --until-reference --screenshot "$tmp/view.png" >"$tmp/out" 2>"$tmp/err"; then
  echo "FAIL: whitted view --until-reference exited non-zero:"; cat "$tmp/out" "$tmp/err"; exit 1
fi
reached="$(grep "^whitted view: reference reached in [0-9.]* s since the camera stopped (64 spp at 40x24, " "$tmp/out")"
if [ -z "$reached" ]; then echo "FAIL: no 'reference reached' line:"; cat "$tmp/out" "$tmp/err"; exit 1; fi
if ! "$whitted" render "$root/scenes/default.json" "${args[@]}" --quality reference -o "$tmp/render.png" \
    >"$tmp/render.log" 2>&1; then
  echo "FAIL: whitted render --quality reference exited non-zero:"; cat "$tmp/render.log"; exit 1
fi
python3 "$root/tests/cli/pngdiff.py" "$tmp/view.png" "$tmp/render.png" 1 0.01 "viewer's climb matches the reference" ||
  exit 1
echo "${reached#whitted view: }"
