// Large host arrays: transparent huge pages for them, and a parallel loop over their elements.
//
// The BVH build of a large scene is bound by first touches of fresh memory as much as by its
// arithmetic: on this project's machine (a VM, 4 KiB pages) page faults were 14-17 % of a
// 10M-sphere build (perf). Debian's kernel gives huge pages only where asked (transparent
// hugepage "madvise" mode), so the builder asks for the arrays it fills.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <system_error>
#include <thread>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif
#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace whitted {

// Asks the kernel to back [p, p + bytes) with huge pages where it can (madvise MADV_HUGEPAGE on
// the whole 2 MiB pages inside it; nothing below 4 MiB, nothing where the call is unknown). Only
// pages not yet touched change, so call it before filling the memory.
inline void adviseHugePages(const void* p, size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr uintptr_t kHuge = uintptr_t(2) << 20;
  if (p == nullptr || bytes < 2 * kHuge) return;
  uintptr_t lo = (reinterpret_cast<uintptr_t>(p) + kHuge - 1) & ~(kHuge - 1);
  uintptr_t hi = (reinterpret_cast<uintptr_t>(p) + bytes) & ~(kHuge - 1);
  if (hi > lo) madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE);  // advice: failure is harmless
#else
  (void)p;
  (void)bytes;
#endif
}

// Gives the kernel back the whole pages inside [p, p + bytes), memory still allocated but whose
// contents are dead (madvise MADV_DONTNEED: they read as zeros if touched again; nothing below
// 1 MiB, nothing where the call is unknown). The BVH builder's refs of a node that a spatial
// split copies into its children's arrays: the whole scene's, once, at a large soup's root.
inline void releaseDeadPages(const void* p, size_t bytes) {
#if defined(__linux__) && defined(MADV_DONTNEED)
  constexpr uintptr_t kPage = 4096;
  if (p == nullptr || bytes < (uintptr_t(1) << 20)) return;
  uintptr_t lo = (reinterpret_cast<uintptr_t>(p) + kPage - 1) & ~(kPage - 1);
  uintptr_t hi = (reinterpret_cast<uintptr_t>(p) + bytes) & ~(kPage - 1);
  if (hi > lo) madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_DONTNEED);
#else
  (void)p;
  (void)bytes;
#endif
}

// v.reserve(n), and the reserved memory advised as above.
template <class T>
void reserveHuge(std::vector<T>& v, size_t n) {
  v.reserve(n);
  adviseHugePages(v.data(), v.capacity() * sizeof(T));
}

// Gives the kernel back the pages of freed memory that the allocator keeps (glibc's
// malloc_trim; nothing elsewhere). glibc serves blocks below its mmap threshold, which rises
// to 32 MiB once a block that large is freed, from its heaps, and keeps a freed block's pages
// unless it lies at a heap's top: the BVH builder's tasks (nodes and leaf orders of 64 KiB to
// a few MiB each, freed in emit's order) left 680 MiB of a 10^7-triangle build resident
// after they were all freed (docs/scaling.md). Call it where many such blocks have just died.
inline void returnFreedMemory() {
#if defined(__GLIBC__)
  malloc_trim(0);
#endif
}

// The host memory the kernel says a new allocation can have without swapping (Linux
// MemAvailable), 0 where unknown.
inline size_t availableHostBytes() {
#if defined(__linux__)
  if (FILE* f = std::fopen("/proc/meminfo", "r")) {
    char line[256];
    unsigned long long kb = 0;
    while (std::fgets(line, sizeof line, f))
      if (std::sscanf(line, "MemAvailable: %llu kB", &kb) == 1) break;
    std::fclose(f);
    return static_cast<size_t>(kb) * 1024;
  }
#endif
  return 0;
}

inline int hardwareThreads() { return static_cast<int>(std::max(1u, std::thread::hardware_concurrency())); }

// Runs fn(begin, end) over [0, n) cut into at most `threads` contiguous chunks of at least
// `grain` elements, on that many threads (the caller's among them); each chunk is whole, so
// results written per element or per chunk do not depend on the number of threads unless fn
// makes them. threads <= 0: one per core.
template <class Fn>
void parallelChunks(size_t n, int threads, size_t grain, Fn fn) {
  size_t t = static_cast<size_t>(threads > 0 ? threads : hardwareThreads());
  t = std::max<size_t>(1, std::min(t, n / std::max<size_t>(1, grain)));
  if (t <= 1) {
    fn(size_t(0), n);
    return;
  }
  std::vector<std::thread> pool;
  std::vector<std::exception_ptr> failed(t);
  size_t per = (n + t - 1) / t;
  auto run = [&](size_t k) {
    try {
      fn(std::min(n, k * per), std::min(n, (k + 1) * per));
    } catch (...) {
      failed[k] = std::current_exception();
    }
  };
  for (size_t k = 1; k < t; ++k) {
    try {
      pool.emplace_back(run, k);
    } catch (const std::system_error&) {
      run(k);  // no thread to be had: the chunk on this one
    }
  }
  run(0);
  for (std::thread& th : pool) th.join();
  for (const std::exception_ptr& e : failed)
    if (e) std::rethrow_exception(e);
}

}  // namespace whitted
