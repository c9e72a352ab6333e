// When the control loop's next tick starts: the two sleeping policies, kept apart.
//
//   periodic  clock_nanosleep(TIMER_ABSTIME, CLOCK_MONOTONIC) to the tick's ABSOLUTE deadline;
//             lateness = wake - deadline.
//   aligned   (loop.align_to_mocap) a tick starts as soon as a mocap frame arrives (FrameSignal,
//             notified by the mocap receiver thread) inside a window of +-half a frame period
//             around its nominal deadline; no frame in the window -> it starts at the window's
//             end, so a stalled stream never stops the loop. Lateness is measured from the
//             frame's receive time (or from the window's end).
//             With a spin (loop.frame_spin_us) the wait spins instead of sleeping in
//             [expected - spin, expected + spin], expected = the last frame's receive time plus
//             whole frame periods (expected_frame_ns): a halted CPU/vCPU woken by the receiver's
//             futex wake costs tens to hundreds of us; at most 2 x spin of CPU per tick.
// Either way the nominal deadlines stay absolute (deadline += period), so the mean rate stays
// the configured one; missed deadlines are skipped, not caught up.
#pragma once

#include <atomic>
#include <cstdint>

#include "skein/rt/frame_signal.hpp"

namespace skein::rt {

/// One wake-up.
struct TickWake {
  std::int64_t wake_ns = 0;  // CLOCK_MONOTONIC when the tick starts
  std::int64_t late_ns = 0;  // how late (see above)
};

/// Sleeps to the absolute deadline `deadline_ns`. Control-loop safe (it is a loop's sleep).
TickWake wait_periodic(std::int64_t deadline_ns) noexcept;
/// Sleeps until a frame arrives in [deadline - half, deadline + half], or to the window's end;
/// `by_frame` says which. Frames that came before the window opened belong to the previous
/// tick. Control-loop safe.
TickWake wait_aligned(std::int64_t deadline_ns, std::int64_t half_ns, const FrameSignal& frames,
                      bool& by_frame, std::int64_t spin_ns = 0) noexcept;

/// When the frame after `now_ns` is expected: the latest frame's receive time `last_rx_ns` plus
/// whole frame periods (`frame_ns` = 2 x half the window), the first such time after `now_ns`;
/// 0 when no frame has come yet (or frame_ns <= 0). Pure; control-loop safe.
///   expect = last_rx + k * frame_ns,  k = the smallest integer >= 1 with expect > now
std::int64_t expected_frame_ns(std::int64_t last_rx_ns, std::int64_t frame_ns,
                               std::int64_t now_ns) noexcept;

class TickWaiter {
 public:
  TickWaiter() = default;
  /// `align_half_ns` = 0: periodic; > 0: aligned to `frames` (required then). Before start().
  /// `spin_ns` > 0 (loop.frame_spin_us, aligned only): the wait spins, instead of sleeping, in
  /// [expected - spin, expected + spin] around the frame expected_frame_ns() predicts.
  void configure(std::int64_t period_ns, std::int64_t align_half_ns, const FrameSignal* frames,
                 std::int64_t spin_ns = 0) noexcept {
    period_ = period_ns;
    half_ = align_half_ns;
    frames_ = frames;
    spin_ = spin_ns > 0 ? spin_ns : 0;
  }

  std::int64_t period_ns() const noexcept { return period_; }
  /// The nominal deadline of the tick waited for next.
  std::int64_t deadline_ns() const noexcept { return next_; }

  /// The first deadline: one period after `now_ns`. Control-loop safe.
  void start(std::int64_t now_ns) noexcept { next_ = now_ns + period_; }
  /// Sleeps until the tick due at deadline_ns() may start. Control-loop safe.
  TickWake wait() noexcept;
  /// The next deadline after the tick is done at `now_ns` (missed ones skipped).
  /// Control-loop safe.
  void advance(std::int64_t now_ns) noexcept;

  /// Aligned ticks started by a frame, and those that reached the window's end. Any thread.
  std::uint64_t aligned() const noexcept { return aligned_.load(std::memory_order_relaxed); }
  std::uint64_t unaligned() const noexcept { return unaligned_.load(std::memory_order_relaxed); }

 private:
  std::int64_t period_ = 0;
  std::int64_t half_ = 0;
  std::int64_t spin_ = 0;
  const FrameSignal* frames_ = nullptr;
  std::int64_t next_ = 0;
  std::atomic<std::uint64_t> aligned_{0}, unaligned_{0};
};

}  // namespace skein::rt
