#!/usr/bin/env bash
# Runs a command with DISPLAY set to a private Xvfb server (for the viewer's tests and figures):
#   tools/xvfb-run.sh [--size WxHxD] COMMAND [ARGS...]
# The server picks a free display number (-displayfd) and reports it once it accepts
# connections; the server is stopped when the command ends (also on errors and signals). Exits with the
# command's status, or 77 when no server could be started (tests treat it as "skipped").
set -u
size="1024x768x24"
if [ "${1:-}" = "--size" ]; then size="$2"; shift 2; fi
if [ $# -eq 0 ]; then echo "usage: xvfb-run.sh [--size WxHxD] COMMAND [ARGS...]" >&2; exit 2; fi
if ! command -v Xvfb >/dev/null 2>&1; then
  echo "xvfb-run.sh: Xvfb is not installed (tools/install-deps.sh installs it)" >&2; exit 77
fi
pid=""
cleanup() {
  if [ -n "$pid" ]; then kill "$pid" 2>/dev/null; wait "$pid" 2>/dev/null; fi
}
trap cleanup EXIT
trap 'exit 130' INT TERM
log="$(mktemp)"
dfile="$(mktemp)"
# -displayfd: the server picks a free display number itself and writes it once it accepts
# connections, so two scripts starting at once cannot take each other's server for their own.
Xvfb -displayfd 3 -screen 0 "$size" -nolisten tcp 3>"$dfile" >"$log" 2>&1 &
pid=$!
n=""
for _ in $(seq 1 200); do
  if [ -s "$dfile" ]; then n="$(tr -dc '0-9' <"$dfile")"; break; fi
  kill -0 "$pid" 2>/dev/null || break
  sleep 0.05
done
if [ -z "$n" ]; then
  echo "xvfb-run.sh: could not start Xvfb: $(tail -n 3 "$log")" >&2; rm -f "$log" "$dfile"; exit 77
fi
rm -f "$log" "$dfile"
export DISPLAY=":$n"
"$@"
