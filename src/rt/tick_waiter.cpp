// The control loop's sleeping policies (see tick_waiter.hpp).
#include "skein/rt/tick_waiter.hpp"

#include <time.h>

#include <algorithm>
#include <cerrno>

#include "skein/rt/clock.hpp"

namespace skein::rt {

namespace {
void sleep_until(std::int64_t ns) noexcept {
  const timespec dl = to_timespec(ns);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &dl, nullptr) == EINTR) {
  }
}
}  // namespace

TickWake wait_periodic(std::int64_t deadline_ns) noexcept {
  sleep_until(deadline_ns);
  TickWake w;
  w.wake_ns = mono_ns();
  w.late_ns = w.wake_ns - deadline_ns;
  return w;
}

namespace {
/// floor(a / b) for b > 0.
std::int64_t floor_div(std::int64_t a, std::int64_t b) noexcept {
  const std::int64_t q = a / b;
  return (a % b != 0 && a < 0) ? q - 1 : q;
}
}  // namespace

AlignedPlan plan_aligned(std::int64_t deadline_ns, std::int64_t half_ns, std::int64_t spin_ns,
                         std::int64_t last_rx_ns, std::int64_t used_rx_ns) noexcept {
  AlignedPlan p;
  const std::int64_t frame = 2 * half_ns;
  p.expect_ns = deadline_ns;
  if (last_rx_ns > 0 && frame > 0) {
    const std::int64_t k = floor_div(deadline_ns - last_rx_ns + half_ns, frame);
    const std::int64_t k_min =
        used_rx_ns > 0 ? floor_div(used_rx_ns + half_ns - last_rx_ns, frame) + 1 : k;
    p.expect_ns = last_rx_ns + std::max(k, k_min) * frame;
  }
  p.open_ns = p.expect_ns - half_ns;
  p.close_ns = p.expect_ns + half_ns;
  p.spin_from_ns = p.close_ns;
  p.spin_until_ns = p.close_ns;
  if (spin_ns > 0) {
    p.spin_from_ns = std::max(p.expect_ns - spin_ns, p.open_ns);
    p.spin_until_ns = std::min(p.expect_ns + spin_ns, p.close_ns);
  }
  return p;
}

// Sleep to the window's opening; a frame already in it starts the tick. Else, with a spin: sleep
// (futex) to expect - spin, spin to expect + spin, expect re-planned from the newest frame
// (frames before the opening refine the grid) and moved by the receiver's notify lag (the spin
// ends on the notify, which comes after the decode); then sleep (futex) to the window's end. A
// frame at any point ends the wait. The spin is bounded by 2 x spin per tick.
TickWake wait_aligned(std::int64_t deadline_ns, std::int64_t half_ns, const FrameSignal& frames,
                      bool& by_frame, std::int64_t spin_ns, std::int64_t used_rx_ns) noexcept {
  const AlignedPlan p =
      plan_aligned(deadline_ns, half_ns, spin_ns, frames.last_rx_ns(), used_rx_ns);
  sleep_until(p.open_ns);
  const std::uint32_t seen = frames.seq();
  const std::int64_t rx = frames.last_rx_ns();
  by_frame = frame_starts_tick(rx, p.open_ns, used_rx_ns);
  if (!by_frame && spin_ns > 0) {
    const AlignedPlan q = plan_aligned(p.expect_ns, half_ns, spin_ns, rx, used_rx_ns);
    const std::int64_t lag = notify_lag_ns(frames.last_notify_ns(), rx, half_ns);
    const std::int64_t until = std::min(q.spin_until_ns + lag, p.close_ns);
    if (q.spin_from_ns + lag < until)
      by_frame = frames.wait_newer(seen, q.spin_from_ns + lag) || frames.spin_newer(seen, until);
  }
  if (!by_frame) by_frame = frames.wait_newer(seen, p.close_ns);
  TickWake w;
  w.wake_ns = mono_ns();
  w.late_ns = w.wake_ns - (by_frame ? frames.last_rx_ns() : p.close_ns);
  return w;
}

TickWake TickWaiter::wait() noexcept {
  if (half_ == 0 || frames_ == nullptr) return wait_periodic(next_);
  bool by_frame = false;
  const TickWake w = wait_aligned(next_, half_, *frames_, by_frame, spin_, used_rx_);
  used_rx_ = frames_->last_rx_ns();
  (by_frame ? aligned_ : unaligned_).fetch_add(1, std::memory_order_relaxed);
  return w;
}

void TickWaiter::advance(std::int64_t now_ns) noexcept {
  next_ += period_;
  while (next_ <= now_ns) next_ += period_;
}

}  // namespace skein::rt
