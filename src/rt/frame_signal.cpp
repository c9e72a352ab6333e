#include "skein/rt/frame_signal.hpp"

#include <linux/futex.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <climits>

#include "skein/rt/clock.hpp"

namespace skein::rt {
namespace {

// The futex word is the atomic's object representation (std::atomic<uint32_t> is lock-free and
// has the size of uint32_t on every Linux target).
static_assert(sizeof(std::atomic<std::uint32_t>) == sizeof(std::uint32_t));
static_assert(std::atomic<std::uint32_t>::is_always_lock_free);

std::uint32_t* word(const std::atomic<std::uint32_t>& a) noexcept {
  return const_cast<std::uint32_t*>(reinterpret_cast<const std::uint32_t*>(&a));
}

/// One pause of a spin-wait (x86 PAUSE, aarch64 YIELD): cheaper for the sibling hyperthread.
inline void cpu_relax() noexcept {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#elif defined(__aarch64__)
  asm volatile("yield" ::: "memory");
#endif
}

}  // namespace

bool FrameSignal::spin_newer(std::uint32_t seen, std::int64_t until_ns) const noexcept {
  for (int k = 0;; ++k) {
    if (seq_.load(std::memory_order_acquire) != seen) return true;
    if ((k & 15) == 0 && mono_ns() >= until_ns) return seq_.load(std::memory_order_acquire) != seen;
    cpu_relax();
  }
}

void FrameSignal::notify(std::int64_t rx_ns) noexcept {
  rx_ns_.store(rx_ns, std::memory_order_release);
  notify_ns_.store(mono_ns(), std::memory_order_release);
  seq_.fetch_add(1, std::memory_order_acq_rel);
  syscall(SYS_futex, word(seq_), FUTEX_WAKE_PRIVATE, INT_MAX, nullptr, nullptr, 0);
}

bool FrameSignal::wait_newer(std::uint32_t seen, std::int64_t deadline_ns) const noexcept {
  const timespec dl = to_timespec(deadline_ns);
  for (;;) {
    if (seq_.load(std::memory_order_acquire) != seen) return true;
    if (mono_ns() >= deadline_ns) return false;
    // FUTEX_WAIT_BITSET takes an ABSOLUTE CLOCK_MONOTONIC timeout; it returns at once (EAGAIN)
    // if the word no longer equals `seen`, so a notify between the load and the wait is not lost.
    const long rc = syscall(SYS_futex, word(seq_), FUTEX_WAIT_BITSET_PRIVATE, seen, &dl, nullptr,
                            FUTEX_BITSET_MATCH_ANY);
    if (rc != 0 && errno == ETIMEDOUT) return seq_.load(std::memory_order_acquire) != seen;
  }
}

}  // namespace skein::rt
