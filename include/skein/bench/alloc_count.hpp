// The counters of the counting allocator (alloc_counter.hpp), without the replacement operators:
// start()/stop() for any translation unit (e.g. the bench's fleet run), while exactly one
// translation unit of the binary (its main file) includes alloc_counter.hpp, which defines the
// operators that feed these counters. Without that header in the binary nothing is counted.
#pragma once

#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

namespace skein::bench::alloc {

inline std::atomic<bool> g_counting{false};
inline std::atomic<long> g_count{0};
inline std::atomic<long> g_only_tid{0};  // 0: count every thread

/// The calling thread's kernel tid (cached per thread).
inline long this_tid() noexcept {
  thread_local const long tid = static_cast<long>(::syscall(SYS_gettid));
  return tid;
}

/// Starts counting from zero; tid 0 counts every thread, else only that thread.
inline void start(long tid = 0) noexcept {
  g_only_tid.store(tid, std::memory_order_relaxed);
  g_count.store(0, std::memory_order_relaxed);
  g_counting.store(true, std::memory_order_seq_cst);
}
/// Stops counting and returns the allocations counted since start().
inline long stop() noexcept {
  g_counting.store(false, std::memory_order_seq_cst);
  return g_count.load(std::memory_order_relaxed);
}

inline void note() noexcept {
  if (!g_counting.load(std::memory_order_relaxed)) return;
  const long only = g_only_tid.load(std::memory_order_relaxed);
  if (only == 0 || only == this_tid()) g_count.fetch_add(1, std::memory_order_relaxed);
}

inline void* counted(std::size_t n) {
  note();
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
inline void* counted_aligned(std::size_t n, std::align_val_t al) {
  note();
  const std::size_t a =
      static_cast<std::size_t>(al) < sizeof(void*) ? sizeof(void*) : static_cast<std::size_t>(al);
  void* p = nullptr;
  if (::posix_memalign(&p, a, n ? n : 1) == 0) return p;
  throw std::bad_alloc();
}

}  // namespace skein::bench::alloc
