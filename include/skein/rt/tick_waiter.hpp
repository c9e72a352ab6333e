// When the control loop's next tick starts: the two sleeping policies, kept apart.
//
//   periodic  clock_nanosleep(TIMER_ABSTIME, CLOCK_MONOTONIC) to the tick's ABSOLUTE deadline;
//             lateness = wake - deadline.
//   aligned   (loop.align_to_mocap) a tick starts as soon as its mocap frame arrives (FrameSignal,
//             notified by the mocap receiver thread): the frame expected nearest its nominal
//             deadline (plan_aligned). The window, +-half a frame period, is centred on that
//             frame's expected arrival (the last frame's receive time plus whole frame periods),
//             not on the deadline: a deadline grid that runs free against the mocap grid would
//             otherwise leave some ticks' frame at a window edge, where jitter of a few hundred
//             us flips the tick to "window's end, a pose one frame old" and that frame's rc goes
//             out a loop period later (issue #18). No frame in the window -> the tick starts at
//             the window's end, so a stalled stream never stops the loop. A frame that arrived in
//             the window before the loop's sleep ended starts the tick at once (frame_starts_tick).
//             Lateness is measured from the frame's receive time (or from the window's end).
//             With a spin (loop.frame_spin_us) the wait spins instead of sleeping in
//             [expected - spin, expected + spin] (inside the window; moved by the receiver's
//             decode time, notify_lag_ns, as the notify is what ends it): a halted CPU/vCPU woken
//             by the receiver's futex wake costs tens to hundreds of us; at most 2 x spin of CPU
//             per tick. A frame ends the wait at any point of it (futex or spin).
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
/// One aligned tick's wait, from times alone. Pure; control-loop safe.
///   frame  = 2 x half (the mocap frame period)
///   expect = last_rx + max(k, k_min) * frame: the frame expected nearest the deadline,
///            k = floor((deadline - last_rx) / frame + 1/2), |expect - deadline| <= half, but
///            never one whose window holds a frame the previous tick saw (`used_rx`):
///            k_min = floor((used_rx + half - last_rx) / frame) + 1, so open > used_rx (at a
///            deadline midway between two frames the stamps' jitter may pick either; this keeps
///            two ticks from wanting one frame; used_rx <= 0: none). No frame yet (last_rx <= 0):
///            expect = deadline
///   open   = expect - half, close = expect + half (the window)
///   spin   = [max(expect - spin, open), min(expect + spin, close)]; spin 0: from = until = close
struct AlignedPlan {
  std::int64_t expect_ns = 0;
  std::int64_t open_ns = 0;
  std::int64_t close_ns = 0;
  std::int64_t spin_from_ns = 0;
  std::int64_t spin_until_ns = 0;  // <= spin_from_ns: no spin
};
AlignedPlan plan_aligned(std::int64_t deadline_ns, std::int64_t half_ns, std::int64_t spin_ns,
                         std::int64_t last_rx_ns, std::int64_t used_rx_ns = 0) noexcept;

/// Whether the latest frame (received at `rx_ns`) starts the tick whose window opens at
/// `open_ns` without waiting: it arrived in the window (rx >= open) and is not the frame the
/// previous tick started on or saw (rx > used_rx_ns). Pure; control-loop safe.
constexpr bool frame_starts_tick(std::int64_t rx_ns, std::int64_t open_ns,
                                 std::int64_t used_rx_ns) noexcept {
  return rx_ns > 0 && rx_ns >= open_ns && rx_ns > used_rx_ns;
}

/// How long after its receive stamp a frame is notified (the receiver decodes and writes the
/// poses in between): notify - rx, clamped to [0, half / 2]; 0 when either is unknown. The spin
/// is moved by it, so that it spins around the notify it waits for. Pure; control-loop safe.
constexpr std::int64_t notify_lag_ns(std::int64_t notify_ns, std::int64_t rx_ns,
                                     std::int64_t half_ns) noexcept {
  if (notify_ns <= 0 || rx_ns <= 0 || notify_ns <= rx_ns) return 0;
  return notify_ns - rx_ns < half_ns / 2 ? notify_ns - rx_ns : half_ns / 2;
}

/// Sleeps until the tick's frame arrives in the window plan_aligned(deadline, half, spin,
/// frames.last_rx_ns()) gives, or to the window's end; `by_frame` says which. `used_rx_ns`: the
/// receive time of the latest frame the previous tick saw (0: none); frames at or before it, or
/// before the window opened, belong to the previous tick. Control-loop safe.
TickWake wait_aligned(std::int64_t deadline_ns, std::int64_t half_ns, const FrameSignal& frames,
                      bool& by_frame, std::int64_t spin_ns = 0,
                      std::int64_t used_rx_ns = 0) noexcept;

class TickWaiter {
 public:
  TickWaiter() = default;
  /// `align_half_ns` = 0: periodic; > 0: aligned to `frames` (required then). Before start().
  /// `spin_ns` > 0 (loop.frame_spin_us, aligned only): the wait spins, instead of sleeping, in
  /// [expected - spin, expected + spin] around the frame plan_aligned() expects.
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
  std::int64_t used_rx_ = 0;  // the latest frame's receive time when the last tick started
  std::atomic<std::uint64_t> aligned_{0}, unaligned_{0};
};

}  // namespace skein::rt
