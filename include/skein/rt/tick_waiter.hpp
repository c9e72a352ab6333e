// When the control loop's next tick starts: the two sleeping policies, kept apart.
//
//   periodic  clock_nanosleep(TIMER_ABSTIME, CLOCK_MONOTONIC) to the tick's ABSOLUTE deadline;
//             lateness = wake - deadline.
//   aligned   (loop.align_to_mocap) a tick starts as soon as a mocap frame arrives (FrameSignal,
//             notified by the mocap receiver thread) inside a window of +-half a frame period
//             around its nominal deadline; no frame in the window -> it starts at the window's
//             end, so a stalled stream never stops the loop. Lateness is measured from the
//             frame's receive time (or from the window's end).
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
                      bool& by_frame) noexcept;

class TickWaiter {
 public:
  TickWaiter() = default;
  /// `align_half_ns` = 0: periodic; > 0: aligned to `frames` (required then). Before start().
  void configure(std::int64_t period_ns, std::int64_t align_half_ns,
                 const FrameSignal* frames) noexcept {
    period_ = period_ns;
    half_ = align_half_ns;
    frames_ = frames;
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
  const FrameSignal* frames_ = nullptr;
  std::int64_t next_ = 0;
  std::atomic<std::uint64_t> aligned_{0}, unaligned_{0};
};

}  // namespace skein::rt
