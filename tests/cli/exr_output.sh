#!/usr/bin/env bash
# `whitted render --exr`: one scanline EXR holding the beauty image (R, G, B) and the AOVs
# (depth.Z, normal.X/Y/Z) as 32-bit float channels, checked with exrheader (skipped when
# OpenEXR's tools are not installed). An unwritable path exits 1 naming the file and leaves
# nothing behind; a wrong extension is a usage error.
set -u
whitted="$1"; root="$2"
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
scene="$root/scenes/default.json"
fail=0
checked="channels R, G, B, depth.Z, normal.X/Y/Z"

err="$("$whitted" render "$scene" --width 32 --height 24 --exr "$tmp/out.exr" 2>&1 >/dev/null)"; rc=$?
if [ "$rc" -ne 0 ] || [ ! -s "$tmp/out.exr" ]; then
  echo "FAIL: whitted render --exr -> exit $rc, stderr: $err"; exit 1
fi
if [ "$(head -c 4 "$tmp/out.exr" | od -An -tx1 | tr -d ' \n')" != "762f3101" ]; then
  echo "FAIL: $tmp/out.exr does not start with the EXR magic number"; fail=1
fi

if command -v exrheader >/dev/null 2>&1; then
  header="$(exrheader "$tmp/out.exr" 2>&1)" || { echo "FAIL: exrheader: $header"; fail=1; }
  for c in R G B depth.Z normal.X normal.Y normal.Z; do
    if ! grep -qE "^ +$c, 32-bit floating-point" <<<"$header"; then
      echo "FAIL: channel $c missing (or not float) in: $header"; fail=1
    fi
  done
  grep -q "dataWindow (type box2i): (0 0) - (31 23)" <<<"$header" ||
    { echo "FAIL: not 32x24: $header"; fail=1; }
  grep -q "scanlineimage" <<<"$header" || { echo "FAIL: not a scanline image: $header"; fail=1; }
else
  echo "exrheader is not installed (Debian package openexr): channel check skipped"
  checked="channels not checked"
fi

err="$("$whitted" render "$scene" --width 16 --height 16 --exr "$tmp/no/such/dir/x.exr" 2>&1 >/dev/null)"; rc=$?
if [ "$rc" -ne 1 ] || ! grep -qF "$tmp/no/such/dir/x.exr: cannot write" <<<"$err" ||
   [ "$(wc -l <<<"$err")" -ne 1 ]; then
  echo "FAIL: unwritable --exr -> exit $rc, stderr: $err (want exit 1, one line naming the file)"; fail=1
fi
WHITTED_FAULT=write-enospc "$whitted" render "$scene" --width 16 --height 16 --exr "$tmp/full.exr" \
  >/dev/null 2>&1
rc=$?
[ "$rc" -eq 1 ] || { echo "FAIL: --exr on a full disk -> exit $rc, want 1"; fail=1; }
leftover="$(find "$tmp" -mindepth 1 ! -name out.exr)"
[ -z "$leftover" ] || { echo "FAIL: left behind: $leftover"; fail=1; }

err="$("$whitted" render "$scene" --exr "$tmp/x.pfm" 2>&1 >/dev/null)"; rc=$?
if [ "$rc" -ne 2 ] || ! grep -q "expected a .exr" <<<"$err"; then
  echo "FAIL: --exr x.pfm -> exit $rc, stderr: $err (want a usage error)"; fail=1
fi

if [ "$fail" -ne 0 ]; then exit 1; fi
echo "exr output: $checked; failures exit 1 naming the file"
