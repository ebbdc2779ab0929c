#!/usr/bin/env bash
# SIGINT or SIGTERM during a long render: whitted stops at the next tile with exit 130 and leaves
# neither the output files nor a temporary file; a second signal ends it at once, also with 130
# and nothing left. Every render is bounded by a watchdog that kills it after 90 s.
set -u
whitted="$1"; root="$2"
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
fail=0
scene="$root/scenes/default.json"
# Minutes of work on lavapipe, in short tiles so that a signal is seen within a fraction of a second.
long=(render "$scene" --width 2048 --height 2048 --spp 64 --tile 32 --progress)

interrupt() {  # interrupt SIGNAL COUNT: signals a render COUNT times once its first tile is done
  local sig="$1" count="$2" out="$tmp/$1-$2"
  mkdir "$out"
  "$whitted" "${long[@]}" -o "$out/x.png" --hdr "$out/x.pfm" 2>"$out.log" &
  local pid=$!
  # The watchdog stops its sleep when it is stopped and holds none of ctest's output: an orphaned
  # `sleep 90` kept ctest's pipe open, and so this test running, for 90 s after its last render.
  ( trap 'kill "$nap" 2>/dev/null; exit 0' TERM; sleep 90 & nap=$!; wait "$nap"; kill -KILL "$pid" 2>/dev/null ) \
    >/dev/null 2>&1 &
  local watchdog=$!
  local started=0
  for _ in $(seq 1 600); do  # up to 60 s for the scene, the device and the first tile
    if grep -q "rendering" "$out.log" 2>/dev/null; then started=1; break; fi
    kill -0 "$pid" 2>/dev/null || break
    sleep 0.1
  done
  for _ in $(seq 1 "$count"); do kill "-$sig" "$pid" 2>/dev/null; sleep 0.05; done
  wait "$pid"
  local rc=$?
  kill "$watchdog" 2>/dev/null; wait "$watchdog" 2>/dev/null
  if [ "$started" -ne 1 ]; then
    echo "FAIL: $sig x$count: the render never started: $(tr '\r' '\n' <"$out.log" | tail -n 3)"; fail=1; return
  fi
  if [ "$rc" -ne 130 ]; then
    echo "FAIL: $sig x$count during a render -> exit $rc, want 130: $(tr '\r' '\n' <"$out.log" | tail -n 3)"; fail=1
  fi
  if [ "$count" -eq 1 ] && ! grep -q "interrupted" "$out.log"; then
    echo "FAIL: $sig: no 'interrupted' message: $(tr '\r' '\n' <"$out.log" | tail -n 3)"; fail=1
  fi
  if [ -n "$(ls -A "$out")" ]; then echo "FAIL: $sig x$count left $(ls -A "$out")"; fail=1; fi
}
interrupt INT 1
interrupt TERM 1
interrupt INT 2
if [ "$fail" -ne 0 ]; then exit 1; fi
echo "signals: SIGINT and SIGTERM mid-render exit 130 with nothing written, a second signal too"
