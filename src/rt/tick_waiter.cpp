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

std::int64_t expected_frame_ns(std::int64_t last_rx_ns, std::int64_t frame_ns,
                               std::int64_t now_ns) noexcept {
  if (last_rx_ns <= 0 || frame_ns <= 0) return 0;
  if (last_rx_ns > now_ns) return last_rx_ns + frame_ns;
  const std::int64_t k = (now_ns - last_rx_ns) / frame_ns + 1;
  return last_rx_ns + k * frame_ns;
}

// With a spin: sleep (futex) to expected - spin, spin to expected + spin, then sleep again to the
// window's end; a frame at any point ends the wait. The spin is bounded by 2 x spin per tick.
TickWake wait_aligned(std::int64_t deadline_ns, std::int64_t half_ns, const FrameSignal& frames,
                      bool& by_frame, std::int64_t spin_ns) noexcept {
  sleep_until(deadline_ns - half_ns);
  const std::uint32_t seen = frames.seq();
  const std::int64_t end = deadline_ns + half_ns;
  by_frame = false;
  if (spin_ns > 0) {
    const std::int64_t expect = expected_frame_ns(frames.last_rx_ns(), 2 * half_ns, mono_ns());
    if (expect > 0 && expect - spin_ns < end) {
      by_frame = frames.wait_newer(seen, expect - spin_ns) ||
                 frames.spin_newer(seen, std::min(expect + spin_ns, end));
    }
  }
  if (!by_frame) by_frame = frames.wait_newer(seen, end);
  TickWake w;
  w.wake_ns = mono_ns();
  w.late_ns = w.wake_ns - (by_frame ? frames.last_rx_ns() : deadline_ns + half_ns);
  return w;
}

TickWake TickWaiter::wait() noexcept {
  if (half_ == 0 || frames_ == nullptr) return wait_periodic(next_);
  bool by_frame = false;
  const TickWake w = wait_aligned(next_, half_, *frames_, by_frame, spin_);
  (by_frame ? aligned_ : unaligned_).fetch_add(1, std::memory_order_relaxed);
  return w;
}

void TickWaiter::advance(std::int64_t now_ns) noexcept {
  next_ += period_;
  while (next_ <= now_ns) next_ += period_;
}

}  // namespace skein::rt
