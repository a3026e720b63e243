// accelid/evaluate/heap_tuning.hpp: the allocator setting under which Monte Carlo runs scale across threads.
//
// Why: glibc gives the free memory at the top of a heap back to the kernel as soon as it exceeds 128 KiB
// (M_TRIM_THRESHOLD), and every thread's arena is such a heap. run_monte_carlo() allocates and frees about 1 MB per
// run (a simulated record, the estimators' windows), so each run re-faulted its pages, and page faults of two
// threads serialise in the kernel: the runs did not scale across threads (bench/evaluate_bench.cpp, measured in
// docs/performance.md). Keeping up to 32 MiB of freed memory per heap for reuse costs nothing else.
// Setting the trim threshold switches off glibc's adaptive mmap threshold, which would leave every block of
// 128 KiB or more to a fresh mmap (page faults again): blocks up to 32 MiB come from the heaps too.
// 32 MiB: glibc before 2.35 refuses an mmap threshold above HEAP_MAX_SIZE / 2 (32 MiB on 64-bit). Other C
// libraries have their own allocators (and no mallopt): nothing to do there.
//
// A process-wide setting, so the library never applies it itself: the program does, once at start-up (the
// `accelid` CLI in apps/main.cpp, accelid_bench in bench/evaluate_bench.cpp).
#pragma once

#include <cstdlib>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace accelid {

/// glibc: lets every heap keep up to 32 MiB of freed memory instead of returning it to the kernel at once, and
/// serves blocks up to 32 MiB from the heaps. Elsewhere (or under AddressSanitizer, whose allocator refuses it):
/// nothing. Returns whether the setting was applied.
inline bool keep_freed_memory_in_heaps() noexcept {
#if defined(__GLIBC__)
  constexpr int kBytes = 32 << 20;
  return mallopt(M_TRIM_THRESHOLD, kBytes) == 1 && mallopt(M_MMAP_THRESHOLD, kBytes) == 1;
#else
  return false;
#endif
}

}  // namespace accelid
