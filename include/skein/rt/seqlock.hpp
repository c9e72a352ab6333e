// A single-writer, many-reader seqlock that is legal C++ and correct on weakly ordered CPUs
// (aarch64, the Jetson): the payload lives in relaxed std::atomic words, never a plain memcpy
// over shared memory. Latest-value semantics; a reader never blocks the writer.
//
// Writer: seq <- s+1 (relaxed); release fence; words (relaxed); seq <- s+2 (release).
// Reader: s0 <- seq (acquire); words (relaxed); acquire fence; s1 <- seq (relaxed);
//         valid iff s0 == s1 and s0 is even.
// Each instance is aligned and padded to 128 bytes (two cache lines on x86, one on Apple/ARM
// big cores) so that neighbouring slots never share a line.
#pragma once

#include <atomic>
#include <cstdint>
#include <cstring>
#include <type_traits>

namespace skein::rt {

template <class T>
class alignas(128) Seqlock {
  static_assert(std::is_trivially_copyable_v<T>, "Seqlock payload must be trivially copyable");
  static constexpr std::size_t kWords =
      (sizeof(T) + sizeof(std::uint64_t) - 1) / sizeof(std::uint64_t);

 public:
  Seqlock() noexcept {
    for (auto& w : words_) w.store(0, std::memory_order_relaxed);
  }
  explicit Seqlock(const T& initial) noexcept : Seqlock() { store(initial); }

  /// Publishes a new value. Single writer only. Wait-free; control-loop safe.
  void store(const T& value) noexcept {
    std::uint64_t buf[kWords] = {};
    std::memcpy(buf, &value, sizeof(T));
    const std::uint64_t s = seq_.load(std::memory_order_relaxed);
    seq_.store(s + 1, std::memory_order_relaxed);
    std::atomic_thread_fence(std::memory_order_release);
    for (std::size_t i = 0; i < kWords; ++i) words_[i].store(buf[i], std::memory_order_relaxed);
    seq_.store(s + 2, std::memory_order_release);
  }

  /// One read attempt: true and `out` filled with an untorn value, or false if a write raced.
  /// Wait-free; control-loop safe.
  bool try_load(T& out) const noexcept {
    std::uint64_t buf[kWords];
    const std::uint64_t s0 = seq_.load(std::memory_order_acquire);
    if (s0 & 1U) return false;
    for (std::size_t i = 0; i < kWords; ++i) buf[i] = words_[i].load(std::memory_order_relaxed);
    std::atomic_thread_fence(std::memory_order_acquire);
    const std::uint64_t s1 = seq_.load(std::memory_order_relaxed);
    if (s0 != s1) return false;
    std::memcpy(&out, buf, sizeof(T));
    return true;
  }

  /// Reads the latest value, retrying while a write races. Lock-free (the writer's store is a
  /// few dozen instructions); control-loop safe.
  T load() const noexcept {
    T out;
    while (!try_load(out)) {
    }
    return out;
  }

  /// Number of completed stores (cheap; for change detection).
  std::uint64_t version() const noexcept { return seq_.load(std::memory_order_acquire) / 2; }

 private:
  std::atomic<std::uint64_t> seq_{0};
  std::atomic<std::uint64_t> words_[kWords];
};

}  // namespace skein::rt
