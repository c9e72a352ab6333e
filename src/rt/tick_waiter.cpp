// The control loop's sleeping policies (see tick_waiter.hpp).
#include "skein/rt/tick_waiter.hpp"

#include <time.h>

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

TickWake wait_aligned(std::int64_t deadline_ns, std::int64_t half_ns, const FrameSignal& frames,
                      bool& by_frame) noexcept {
  sleep_until(deadline_ns - half_ns);
  const std::uint32_t seen = frames.seq();
  by_frame = frames.wait_newer(seen, deadline_ns + half_ns);
  TickWake w;
  w.wake_ns = mono_ns();
  w.late_ns = w.wake_ns - (by_frame ? frames.last_rx_ns() : deadline_ns + half_ns);
  return w;
}

TickWake TickWaiter::wait() noexcept {
  if (half_ == 0 || frames_ == nullptr) return wait_periodic(next_);
  bool by_frame = false;
  const TickWake w = wait_aligned(next_, half_, *frames_, by_frame);
  (by_frame ? aligned_ : unaligned_).fetch_add(1, std::memory_order_relaxed);
  return w;
}

void TickWaiter::advance(std::int64_t now_ns) noexcept {
  next_ += period_;
  while (next_ <= now_ns) next_ += period_;
}

}  // namespace skein::rt
