#!/usr/bin/env bash
# CI, second pass: the CPU, shader, device and CLI tests again, built with AddressSanitizer and
# UndefinedBehaviorSanitizer (-DWHITTED_SANITIZE=ON, RelWithDebInfo at -O1 -g1) in build-asan/,
# then the render tests under synchronization validation. Left out of the ctest run, each still
# run by the Release pass (docs/hardening.md):
#   label `slow`    (the 5M-triangle scene and BVH build) they test size, not memory safety, and
#                   take minutes under ASan;
#   label `repeat`  (CMakeLists.txt: the parametrised render cases but one, the larger Robust*
#                   cases) their host code is that of the cases of the same suite run here;
#   RenderAnalytic.*, RenderTiles.*, RenderGolden.*   run by the synchronization validation step
#                   below, on this build, with every check of the validation layer besides.
#   tools/ci-sanitize.sh [CTEST_ARGS...]
# Suppressions (only for the Vulkan loader, lavapipe and LLVM) are in tools/*-suppressions.txt.
set -euo pipefail
cd "$(dirname "$0")/.."
root="$(pwd)"
build="${WHITTED_ASAN_BUILD:-build-asan}"

# The sanitizer runtimes must come first in the process; whitted links them itself. Reports go
# to stderr, so ctest's --output-on-failure shows them; any report fails its test.
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=0:halt_on_error=1:detect_stack_use_after_return=0:suppressions=$root/tools/asan-suppressions.txt"
export LSAN_OPTIONS="suppressions=$root/tools/lsan-suppressions.txt:print_suppressions=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:suppressions=$root/tools/ubsan-suppressions.txt"
# lavapipe and the validation layer are dlopen()ed by the Vulkan loader and dlclose()d again by
# vkDestroyInstance. LeakSanitizer then finds blocks whose only references lived in the
# unmapped libraries and reports them as leaks "in <unknown module>", which no suppression can
# name (62 device tests failed so, each at exit). A tiny preloaded library, built here, opens
# both at start-up in the processes that link the Vulkan loader, with RTLD_NODELETE (and
# RTLD_LOCAL: it exports nothing, unlike preloading the libraries themselves, whose vk* entry
# points would interpose on the loader's), so they stay
# mapped until exit: those false reports disappear and what remains is attributed to its
# library (tools/lsan-suppressions.txt). verify_asan_link_order=0 lets the helper precede the
# ASan runtime in the library list.
keep_libs=""
for lib in libvulkan_lvp.so libVkLayer_khronos_validation.so; do
  # awk reads all of ldconfig's output: exiting at the first match could kill ldconfig with
  # SIGPIPE, which pipefail and set -e turn into a failed CI run (seen: exit 141).
  path="$(ldconfig -p | awk -v l="$lib" '$1 == l && !found { print $NF; found = 1 }')"
  if [ -n "$path" ]; then keep_libs="${keep_libs:+$keep_libs:}$path"; else echo "ci-sanitize: no $lib" >&2; fi
done
export ASAN_OPTIONS="$ASAN_OPTIONS:verify_asan_link_order=0"
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-/tmp/whitted-xdg-$(id -u)}"
mkdir -p "$XDG_RUNTIME_DIR" && chmod 700 "$XDG_RUNTIME_DIR"

t0=$SECONDS
# -O1 -g1 rather than RelWithDebInfo's -O2 -g: ASan's recommended level, and line tables (what
# the reports' file:line needs) without the variable info, which the compiler spends less on.
cmake -S . -B "$build" -G Ninja -DWHITTED_SANITIZE=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" >/dev/null
ninja -C "$build"
keep="$build/whitted-keep-loaded.so"
cat >"$build/whitted-keep-loaded.c" <<'C'
/* Keeps the libraries named in WHITTED_KEEP_LOADED (colon-separated) mapped until exit. */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

__attribute__((constructor)) static void whittedKeepLoaded(void) {
  /* Only where the Vulkan loader is linked (whitted, the tests): the shells, tools and Python of
     the CLI tests would each map lavapipe's LLVM and the layer for nothing (readme_cli took 26 s
     under ASan so, 1.3 s in Release). */
  if (!dlopen("libvulkan.so.1", RTLD_NOW | RTLD_NOLOAD)) return;
  const char* list = getenv("WHITTED_KEEP_LOADED");
  char path[4096];
  while (list && *list) {
    const char* end = strchr(list, ':');
    size_t n = end ? (size_t)(end - list) : strlen(list);
    if (n > 0 && n < sizeof(path)) {
      memcpy(path, list, n);
      path[n] = '\0';
      if (!dlopen(path, RTLD_NOW | RTLD_LOCAL | RTLD_NODELETE))
        fprintf(stderr, "whitted-keep-loaded: %s\n", dlerror());
    }
    list = end ? end + 1 : NULL;
  }
}
C
cc -shared -fPIC -O2 -Wall -Werror -o "$keep" "$build/whitted-keep-loaded.c" -ldl
export WHITTED_KEEP_LOADED="$keep_libs"
preload="$(cd "$(dirname "$keep")" && pwd)/$(basename "$keep")${LD_PRELOAD:+:$LD_PRELOAD}"  # tests only
echo "ci-sanitize: build $((SECONDS - t0)) s"

# The render tests whose command buffers hold the most barriers: run under synchronization
# validation below, so not in the ctest run.
sync_suites=(RenderAnalytic RenderTiles RenderGolden)
sync_filter="$(printf '%s.*:' "${sync_suites[@]}")"
sync_regex="^($(IFS='|'; echo "${sync_suites[*]}"))\\."

t0=$SECONDS
LD_PRELOAD="$preload" ctest --test-dir "$build" --output-on-failure -j2 --timeout 900 -LE 'slow|repeat' \
  -E "$sync_regex" "$@"
echo "ci-sanitize: ctest (ASan+UBSan, without labels slow and repeat, nor ${sync_suites[*]}) $((SECONDS - t0)) s"

# Synchronization validation (tests/gpu/harness.cpp reads WHITTED_SYNC_VALIDATION): those render
# tests, and one CLI render.
t0=$SECONDS
LD_PRELOAD="$preload" WHITTED_SYNC_VALIDATION=1 timeout 900 "$build/test_gpu" --gtest_filter="${sync_filter%:}"
LD_PRELOAD="$preload" timeout 300 "$build/whitted" render scenes/default.json --width 96 --height 72 --spp 2 \
  --sync-validation --stats >/dev/null
echo "ci-sanitize: synchronization validation $((SECONDS - t0)) s"
