#!/usr/bin/env bash
# The pipeline cache (vk::Context): a render leaves a cache file whose header names this device
# (VkPipelineCacheHeaderVersionOne: header size 32, version 1), a second render reads it back
# and still renders the same image, a corrupt file is ignored (never an error), an unwritable
# place only loses the cache, and WHITTED_PIPELINE_CACHE=off writes nothing.
set -u
whitted="$1"; root="$2"
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
scene="$root/scenes/default.json"
fail=0
render() { WHITTED_PIPELINE_CACHE="$1" "$whitted" render "$scene" --width 24 --height 16 -o "$2" 2>&1; }

out="$(render "$tmp/cache/p.bin" "$tmp/a.png")" || { echo "FAIL: first render: $out"; exit 1; }
if [ ! -s "$tmp/cache/p.bin" ]; then echo "FAIL: no cache file written"; exit 1; fi
header="$(head -c 8 "$tmp/cache/p.bin" | od -An -tu4 | tr -s ' ')"
if [ "$header" != " 32 1" ]; then echo "FAIL: cache header words '$header', expected ' 32 1'"; fail=1; fi
out="$(render "$tmp/cache/p.bin" "$tmp/b.png")" || { echo "FAIL: render with the cache: $out"; fail=1; }
cmp -s "$tmp/a.png" "$tmp/b.png" || { echo "FAIL: the image changed with the cache"; fail=1; }
head -c 100 /dev/urandom > "$tmp/cache/p.bin"
out="$(render "$tmp/cache/p.bin" "$tmp/c.png")" || { echo "FAIL: a corrupt cache file broke the render: $out"; fail=1; }
touch "$tmp/file"
out="$(render "$tmp/file/p.bin" "$tmp/d.png")" || { echo "FAIL: an unwritable cache place broke the render: $out"; fail=1; }
out="$(render off "$tmp/e.png")" || { echo "FAIL: render with the cache off: $out"; fail=1; }
if ls "$tmp"/off* >/dev/null 2>&1 || ls ./off >/dev/null 2>&1; then echo "FAIL: 'off' wrote a file"; fail=1; fi
[ "$fail" -eq 0 ] && echo "pipeline cache: written, read back, corrupt and unwritable files tolerated, off honoured"
exit "$fail"
