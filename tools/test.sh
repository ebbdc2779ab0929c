#!/usr/bin/env bash
# The README's second command: install what whitted needs, build it and run the whole test
# suite through ctest. Every device test runs with the Khronos validation layer and fails on
# any message it emits. Then the hardening passes (docs/hardening.md):
#   1. Release build in build/ and every test (ctest; extra arguments go to this ctest)
#   2. tools/ci-sanitize.sh: the tests again under ASan+UBSan (build-asan/), but those labelled
#      `slow` or `repeat`, which pass 1 runs; and the render tests under synchronization validation
#   3. tools/ci-fuzz.sh: every parser's fuzzer for a bounded time (build-fuzz/)
#   4. tools/format-check.sh: advisory until .clang-format-enforced exists
# WHITTED_SKIP_HARDENING=1 stops after pass 1 (a quick local run). At the end it prints each
# pass's time.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/install-deps.sh
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-/tmp/whitted-xdg-$(id -u)}"
mkdir -p "$XDG_RUNTIME_DIR" && chmod 700 "$XDG_RUNTIME_DIR"
# Mesa's on-disk shader cache, one directory for every pass: lavapipe JIT-compiles each pipeline
# as it is created and every device test is a process of its own (one glTF test: 3.6 s cold,
# 2.35 s warm). The Release tests warm it for the sanitizer pass, which runs the same SPIR-V, and
# it stays warm for the next run. Mesa's default place, set here so that both passes share it
# whatever the environment says; a cache turned off would cost every test process its compiles.
export MESA_SHADER_CACHE_DIR="${MESA_SHADER_CACHE_DIR:-${XDG_CACHE_HOME:-$HOME/.cache}/mesa_shader_cache}"
unset MESA_SHADER_CACHE_DISABLE MESA_GLSL_CACHE_DISABLE
mkdir -p "$MESA_SHADER_CACHE_DIR"
start=$SECONDS
times=()
lap() {  # lap NAME: records the time since the last lap
  times+=("$1 $((SECONDS - t0)) s")
  t0=$SECONDS
}
t0=$SECONDS
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
ninja -C build
lap "release build"
ctest --test-dir build --output-on-failure -j2 "$@"
lap "release ctest"
if [ "${WHITTED_SKIP_HARDENING:-0}" = 1 ]; then exit 0; fi
bash tools/ci-sanitize.sh
lap "sanitizer pass"
bash tools/ci-fuzz.sh
lap "fuzz pass"
bash tools/format-check.sh
lap "format check"
echo "test.sh: all passes done in $((SECONDS - start)) s:"
printf '  %s\n' "${times[@]}"
