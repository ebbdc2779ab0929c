#!/usr/bin/env bash
# Device faults (injected through WHITTED_FAULT, src/util/fault.h): a device lost mid-render,
# device memory exhausted and a host too small for the BVH build each give exit 1, one clear
# message and no output file. Every command is bounded by `timeout`, so a hang fails the test
# instead of stalling CI.
set -u
whitted="$1"; root="$2"
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
fail=0
scene="$root/scenes/default.json"
check() {  # check FAULT PATTERN ARGS...
  local fault="$1" pattern="$2"; shift 2
  local err rc
  err="$(WHITTED_FAULT="$fault" timeout 120 "$whitted" render "$scene" "$@" -o "$tmp/out.png" 2>&1 >/dev/null)"
  rc=$?
  if [ "$rc" -ne 1 ] || ! grep -q -- "$pattern" <<<"$err"; then
    echo "FAIL: WHITTED_FAULT=$fault whitted render $* -> exit $rc, stderr: $err (want exit 1 matching '$pattern')"
    fail=1
  fi
  if [ "$(grep -c . <<<"$err")" -gt 2 ]; then echo "FAIL: WHITTED_FAULT=$fault: more than two lines: $err"; fail=1; fi
  if [ -n "$(ls -A "$tmp")" ]; then echo "FAIL: WHITTED_FAULT=$fault left $(ls -A "$tmp")"; fail=1; fi
  rm -rf "${tmp:?}"/*
}
# Lost at the first submission (the scene upload) and in the middle of the tiles.
check device-lost:0 "the device was lost" --width 64 --height 48
check device-lost:3 "the device was lost" --width 256 --height 256 --tile 32
check device-lost:3 "the device was lost" --width 256 --height 256 --tile 32 --validation
# Every allocation fails (the scene upload), or only the large ones (the 4 MiB render target).
check device-oom "device memory exhausted" --width 64 --height 48
check device-oom:2 "device memory exhausted" --width 640 --height 480
check device-oom:2 "device memory exhausted" --width 640 --height 480 --validation
# A scene that the host's memory cannot build (compileGeometry's check against MemAvailable,
# here reading 0 MiB): refused before the build, naming the file.
check host-memory:0 "default.json: .* primitives need about .* MiB of host memory" --width 64 --height 48
# A malformed WHITTED_FAULT is reported, not fatal.
err="$(WHITTED_FAULT=bogus timeout 120 "$whitted" render "$scene" --width 16 --height 16 -o "$tmp/a.png" 2>&1)"
rc=$?
if [ "$rc" -ne 0 ] || ! grep -q "unknown fault 'bogus'" <<<"$err" || [ ! -s "$tmp/a.png" ]; then
  echo "FAIL: WHITTED_FAULT=bogus -> exit $rc, stderr: $err (want exit 0 and a warning)"; fail=1
fi
if [ "$fail" -ne 0 ]; then exit 1; fi
echo "device faults: lost device, exhausted device memory and too little host memory exit 1 with a clear message, nothing written"
