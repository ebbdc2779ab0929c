#!/usr/bin/env bash
# Bad scenes and unwritable outputs: exit code 1, a message naming the file, and no output
# file left behind (writes are atomic).
set -u
whitted="$1"; root="$2"
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
fail=0
check() {  # check PATTERN OUTPUT ARGS...
  local pattern="$1" out="$2"; shift 2
  local err; err="$("$whitted" "$@" 2>&1 >/dev/null)"; local rc=$?
  if [ "$rc" -ne 1 ] || ! grep -q -- "$pattern" <<<"$err"; then
    echo "FAIL: whitted $* -> exit $rc, stderr: $err (want exit 1 matching '$pattern')"; fail=1
  fi
  if [ -n "$out" ] && ls "$out"* >/dev/null 2>&1; then echo "FAIL: output left behind: $(ls "$out"*)"; fail=1; fi
}
echo '{"objects": [' > "$tmp/truncated.json"
check "truncated.json" "$tmp/a.png" render "$tmp/truncated.json" -o "$tmp/a.png"
check "missing.json" "$tmp/b.png" render "$tmp/missing.json" -o "$tmp/b.png"
printf 's 0 0 0 nan\n' > "$tmp/nan.nff"
check "nan.nff" "$tmp/c.png" render "$tmp/nan.nff" -o "$tmp/c.png"
# Scene knobs that the file cannot honour: errors naming the file (and what exists).
check "default.json: --camera chooses within a glTF file" "$tmp/d.png" render "$root/scenes/default.json" --camera 1 -o "$tmp/d.png"
check "default.json: --scene chooses within a glTF file" "$tmp/d.png" render "$root/scenes/default.json" --scene main -o "$tmp/d.png"
check "Box.glb: no scene is named 'nope' (the file's scenes: 0)" "$tmp/e.png" render "$root/scenes/gltf/Box/Box.glb" --scene nope -o "$tmp/e.png"
check "Box.glb: scene 3 does not exist" "$tmp/e.png" render "$root/scenes/gltf/Box/Box.glb" --scene 3 -o "$tmp/e.png"
check "Box.glb: no perspective camera is named 'top'" "$tmp/e.png" render "$root/scenes/gltf/Box/Box.glb" --camera top -o "$tmp/e.png"
check "Box.glb: --camera" "$tmp/e.png" render "$root/scenes/gltf/Box/Box.glb" --camera 0 -o "$tmp/e.png"
check "cannot write" "" render "$root/scenes/default.json" --width 16 --height 16 -o "$tmp/no/such/dir/x.png"
if [ "$fail" -ne 0 ]; then exit 1; fi
echo "bad input: every case exits 1 naming the file, no output left"
