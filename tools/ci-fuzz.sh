#!/usr/bin/env bash
# CI, fuzz pass: builds the libFuzzer targets with clang, ASan and UBSan in build-fuzz/ and runs
# each for a bounded time over a copy of its committed seed corpus (libFuzzer adds the inputs it
# finds to the corpus directory; the committed one stays as it is):
#   fuzz_json  fuzz_nff  fuzz_ply  fuzz_gltf   the scene loaders (tests/fuzz/corpus/{json,nff,ply,gltf})
#   fuzz_cli                         the command line (tests/fuzz/corpus/cli, one argument a line)
# First every input under tests/fuzz/regressions/ is replayed through its target. Two fuzzers run
# at a time (2 cores).
#   tools/ci-fuzz.sh [SECONDS]      seconds per target (default $WHITTED_FUZZ_SECONDS or 30)
# A crash fails the pass and is kept under build-fuzz/findings/TARGET/; turn it into a regression
# test by copying it to tests/fuzz/regressions/ (scenes: with the loader's extension, where
# tests/cpu/test_scene_corpus.cpp loads it; the command line: regressions/cli/NAME.args).
set -euo pipefail
cd "$(dirname "$0")/.."
root="$(pwd)"
build="${WHITTED_FUZZ_BUILD:-build-fuzz}"
seconds="${1:-${WHITTED_FUZZ_SECONDS:-30}}"
export ASAN_OPTIONS="detect_leaks=1:halt_on_error=1:suppressions=$root/tools/asan-suppressions.txt"
export LSAN_OPTIONS="suppressions=$root/tools/lsan-suppressions.txt:print_suppressions=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:suppressions=$root/tools/ubsan-suppressions.txt"

t0=$SECONDS
CXX=clang++ cmake -S . -B "$build" -G Ninja -DWHITTED_FUZZ=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
ninja -C "$build" fuzz
echo "ci-fuzz: build $((SECONDS - t0)) s"

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

# Replays the committed regressions (a plain run over files, no fuzzing).
replay() {  # replay TARGET FILES...
  local target="$1"; shift
  [ "$#" -gt 0 ] || return 0
  if ! "$build/tests/fuzz/fuzz_$target" -close_fd_mask=3 "$@" >"$work/replay-$target.log" 2>&1; then
    echo "ci-fuzz: a regression input crashes fuzz_$target:"; tail -n 40 "$work/replay-$target.log"; return 1
  fi
  echo "ci-fuzz: fuzz_$target replays $# regression input(s)"
}
shopt -s nullglob
replay json tests/fuzz/regressions/*.json
replay nff tests/fuzz/regressions/*.nff
replay ply tests/fuzz/regressions/*.ply
replay gltf tests/fuzz/regressions/*.gltf tests/fuzz/regressions/*.glb
replay cli tests/fuzz/regressions/cli/*.args

fuzz() {  # fuzz TARGET: runs in the background, status in $work/TARGET.rc
  local target="$1"
  local corpus="$work/corpus-$target" findings="$root/$build/findings/$target"
  mkdir -p "$corpus" "$findings"
  cp -r "tests/fuzz/corpus/$target/." "$corpus/"
  local rc=0
  # -timeout: one input over 10 s is a finding (a hang); -rss_limit_mb: so is 2 GiB of memory.
  "$build/tests/fuzz/fuzz_$target" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
    -close_fd_mask=3 -print_final_stats=1 -artifact_prefix="$findings/" "$corpus" \
    >"$work/$target.log" 2>&1 || rc=$?
  echo "$rc" >"$work/$target.rc"
}

t0=$SECONDS
status=0
for pair in "json nff" "ply gltf" "cli"; do
  pids=()
  for target in $pair; do
    fuzz "$target" &
    pids+=($!)
  done
  wait "${pids[@]}" || true
  for target in $pair; do
    rc="$(cat "$work/$target.rc" 2>/dev/null || echo 1)"
    runs="$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$work/$target.log" | grep -o '[0-9]*$' || echo '?')"
    cov="$(grep -o 'cov: [0-9]*' "$work/$target.log" | tail -n 1 || true)"
    corpus_n="$(ls "$work/corpus-$target" | wc -l)"
    if [ "$rc" -ne 0 ]; then
      echo "ci-fuzz: fuzz_$target FOUND A FAILURE (exit $rc) after $runs runs; inputs kept in $build/findings/$target/:"
      grep -E "ERROR|SUMMARY|runtime error|Test unit written" "$work/$target.log" | head -n 20
      tail -n 60 "$work/$target.log"
      status=1
    else
      echo "ci-fuzz: fuzz_$target ${seconds} s, $runs runs, $cov, corpus $corpus_n inputs, no finding"
    fi
  done
done
echo "ci-fuzz: fuzzing $((SECONDS - t0)) s"
exit "$status"
