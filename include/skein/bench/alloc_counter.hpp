// A counting allocator for benchmarks and allocation tests: replaces the global operator new
// (plain, array, nothrow and aligned forms; delete forwards to free) and counts the allocations
// made while counting is on, either by every thread or by ONE thread (by kernel tid), e.g. the
// control loop's thread while other threads keep allocating.
//
// The replacement operators are ordinary (non-inline) definitions, as the standard requires:
// include this header in EXACTLY ONE translation unit of a binary (its main file).
// Counted: every C++ allocation through operator new. Not counted: direct malloc() calls.
// The counters and start()/stop() are in alloc_count.hpp (for any other translation unit).
#pragma once

#include <cstddef>
#include <cstdlib>
#include <new>

#include "skein/bench/alloc_count.hpp"

void* operator new(std::size_t n) {
  return skein::bench::alloc::counted(n);
}
void* operator new[](std::size_t n) {
  return skein::bench::alloc::counted(n);
}
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  try {
    return skein::bench::alloc::counted(n);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  try {
    return skein::bench::alloc::counted(n);
  } catch (...) {
    return nullptr;
  }
}
void* operator new(std::size_t n, std::align_val_t a) {
  return skein::bench::alloc::counted_aligned(n, a);
}
void* operator new[](std::size_t n, std::align_val_t a) {
  return skein::bench::alloc::counted_aligned(n, a);
}
// These deletes ARE the replaced operator new's partners, so free() is the matching call; g++ 12
// at -O1 with ASan inlines them and reports -Wmismatched-new-delete at the free() all the same.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete(void* p, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
