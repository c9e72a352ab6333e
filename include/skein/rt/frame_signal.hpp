// A wake-up from the mocap receiver thread to the control loop: "a new frame has arrived".
// The receiver calls notify() after it has written a frame's poses; the loop, with
// loop.align_to_mocap on, blocks in wait_newer() until a frame newer than the one it last saw
// arrives or an absolute deadline passes (its fallback when the stream stalls).
//
// Lock-free on the notifying side: release stores of the receive and notify times, one release
// increment of
// a 32-bit sequence, and a futex wake (a syscall that never blocks). The waiter sleeps in
// FUTEX_WAIT_BITSET on the sequence word with an absolute CLOCK_MONOTONIC timeout. The sequence's
// release/acquire pair orders the poses written before notify() before the loop's reads.
#pragma once

#include <atomic>
#include <cstdint>

namespace skein::rt {

class FrameSignal {
 public:
  /// Any one producer thread (the mocap receiver). Never blocks; cheap.
  void notify(std::int64_t rx_ns) noexcept;
  /// The current sequence (frames notified so far). Any thread; cheap.
  std::uint32_t seq() const noexcept { return seq_.load(std::memory_order_acquire); }
  /// Receive time (CLOCK_MONOTONIC ns) of the latest notified frame, 0 before the first.
  std::int64_t last_rx_ns() const noexcept { return rx_ns_.load(std::memory_order_acquire); }
  /// When the latest frame was notified (CLOCK_MONOTONIC ns, read in notify()), 0 before the
  /// first: minus last_rx_ns(), the receiver's decode-and-write time after its stamp.
  std::int64_t last_notify_ns() const noexcept {
    return notify_ns_.load(std::memory_order_acquire);
  }
  /// Blocks until seq() != `seen` (true) or CLOCK_MONOTONIC reaches `deadline_ns` (false).
  /// Control-loop safe: no allocation, no lock; it blocks only by design, as the loop's sleep.
  bool wait_newer(std::uint32_t seen, std::int64_t deadline_ns) const noexcept;
  /// The same, but spinning on the sequence (a CPU pause between reads, no syscall) instead of
  /// sleeping in the kernel: for a short, bounded window around an expected frame, so the
  /// waiter's CPU is not halted (a halted vCPU or a deep C-state takes tens to hundreds of us to
  /// wake on an IPI) when the frame comes. Spins at most until `until_ns`. Control-loop safe (no
  /// allocation, no lock, no syscall; it burns CPU until `until_ns` by design).
  bool spin_newer(std::uint32_t seen, std::int64_t until_ns) const noexcept;

 private:
  alignas(64) std::atomic<std::uint32_t> seq_{0};
  std::atomic<std::int64_t> rx_ns_{0};
  std::atomic<std::int64_t> notify_ns_{0};
};

}  // namespace skein::rt
