#!/usr/bin/env bash
# `view` on a scene that takes a while to load and build (a cloud of 400,000 spheres in binary
# PLY, written here) under a private Xvfb: the window is open while the worker loads, builds
# and uploads, and a scripted run names each step on stderr in order (what the title shows with
# its percentage); then it renders its frames with the validation layer quiet. A scene that
# fails to load still exits 1 with its message after the window opened.
set -u
whitted="$1"; root="$2"
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
if ! python3 "$root/tools/make_sphere_cloud.py" 400000 --ply "$tmp/cloud.ply"; then
  echo "FAIL: could not write the cloud"; exit 1
fi
if ! timeout 300 "$root/tools/xvfb-run.sh" "$whitted" view "$tmp/cloud.ply" --width 64 --height 48 --validation \
    --vsync off --frames 2 --target-fps 0 >"$tmp/out" 2>"$tmp/err"; then
  echo "FAIL: whitted view CLOUD exited non-zero:"; cat "$tmp/out" "$tmp/err"; exit 1
fi
fail=0
steps="$(sed -n 's/^whitted: view: //p' "$tmp/err" | tr '\n' ',')"
# Each step is named once, in order; a step quicker than the window's 0.1 s poll may be missed,
# the BVH build of 400,000 spheres is not.
python3 - "$steps" <<'PY' || fail=1
import sys
seen = [s for s in sys.argv[1].split(",") if s]
order = ["loading", "building the BVH", "uploading"]
if "building the BVH" not in seen or len(set(seen)) != len(seen) or seen != [s for s in order if s in seen]:
    print("FAIL: steps named on stderr: %s (want each once, in the order %s)" % (seen, order)); sys.exit(1)
PY
grep -q "2 frames at 64x48" "$tmp/out" || { echo "FAIL: no frame-rate line:"; cat "$tmp/out" "$tmp/err"; fail=1; }
printf 'ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n' >"$tmp/bad.ply"
err="$(timeout 120 "$root/tools/xvfb-run.sh" "$whitted" view "$tmp/bad.ply" --frames 1 2>&1 >/dev/null)"
rc=$?
if [ "$rc" -ne 1 ] || ! grep -q "bad.ply: " <<<"$err"; then
  echo "FAIL: a malformed PLY in the viewer -> exit $rc, stderr: $err (want exit 1 naming the file)"; fail=1
fi
if [ "$fail" -ne 0 ]; then exit 1; fi
echo "viewer loading: steps named in order ($steps) while the window was open, then 2 frames"
