#!/usr/bin/env bash
# --help works for the program and every subcommand (exit 0, every knob listed where it applies),
# and the command-line blocks of docs/cli.md and the README are that help text (tools/readme-cli.py).
set -u
whitted="$1"; root="$2"
fail=0
"$whitted" --help >/dev/null || { echo "FAIL: whitted --help exits $?"; fail=1; }
for cmd in render view info selfcheck bench tradeoff; do
  help="$("$whitted" "$cmd" --help)" || { echo "FAIL: whitted $cmd --help exits $?"; fail=1; }
  case "$cmd" in
    render|view|bench|tradeoff)
      for flag in --spp --max-depth --shadows --kernel --from --scene --background --light-radius; do
        grep -q -- "^  $flag " <<<"$help" || { echo "FAIL: whitted $cmd --help lacks $flag"; fail=1; }
      done ;;
  esac
done
python3 "$root/tools/readme-cli.py" "$whitted" || fail=1
if [ "$fail" -ne 0 ]; then exit 1; fi
echo "help: every command's --help lists its options; the blocks of docs/cli.md and the README match it"
