// FrameSignal: the mocap thread's "new frame" wake-up for an aligned control loop.
#include <catch2/catch.hpp>

#include <time.h>

#include <atomic>
#include <thread>

#include "skein/rt/clock.hpp"
#include "skein/rt/frame_signal.hpp"
#include "skein/rt/tick_waiter.hpp"

namespace {
std::int64_t mono_ns() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}
}  // namespace

TEST_CASE("frame signal: no frame -> wait_newer returns false at its deadline, not before") {
  skein::rt::FrameSignal s;
  const std::int64_t deadline = mono_ns() + 20'000'000;
  CHECK_FALSE(s.wait_newer(s.seq(), deadline));
  CHECK(mono_ns() >= deadline);  // a returned timeout means the deadline passed
  CHECK(s.last_rx_ns() == 0);
}

TEST_CASE("frame signal: a frame already newer than `seen` returns at once with its stamp") {
  skein::rt::FrameSignal s;
  const std::uint32_t seen = s.seq();
  s.notify(12345);
  CHECK(s.seq() == seen + 1);
  CHECK(s.wait_newer(seen, mono_ns() - 1));  // even with a deadline already past
  CHECK(s.last_rx_ns() == 12345);
}

TEST_CASE("frame signal: a waiter sees every notify of another thread, with what it published") {
  // The producer writes a payload before each notify; a waiter woken for frame k must see the
  // payload of frame >= k (the release/acquire pair on the sequence).
  skein::rt::FrameSignal s;
  std::atomic<std::int64_t> payload{0};
  constexpr int kFrames = 2000;
  std::atomic<bool> done{false};
  std::thread producer([&] {
    for (int k = 1; k <= kFrames; ++k) {
      payload.store(k, std::memory_order_relaxed);
      s.notify(k);
      if (k % 16 == 0) std::this_thread::yield();
    }
    done.store(true);
  });
  std::uint32_t seen = 0;
  int wakes = 0, stale = 0;
  while (seen < static_cast<std::uint32_t>(kFrames)) {
    if (!s.wait_newer(seen, mono_ns() + 2'000'000'000)) break;  // 2 s: only if the producer died
    const std::uint32_t now = s.seq();
    if (payload.load(std::memory_order_relaxed) < static_cast<std::int64_t>(now)) ++stale;
    REQUIRE(now > seen);
    seen = now;
    ++wakes;
  }
  producer.join();
  CHECK(done.load());
  CHECK(seen == static_cast<std::uint32_t>(kFrames));
  CHECK(s.last_rx_ns() == kFrames);
  CHECK(wakes >= 1);
  CHECK(stale == 0);
}

TEST_CASE(
    "frame signal: spin_newer returns false at its end, true for a frame from another thread") {
  skein::rt::FrameSignal s;
  CHECK_FALSE(s.spin_newer(s.seq(), mono_ns() + 200'000));
  s.notify(5);
  CHECK(s.spin_newer(0, 0));  // already newer: true even with the end passed
  const std::uint32_t seen = s.seq();
  std::thread t([&s] { s.notify(77); });
  const bool got = s.spin_newer(seen, mono_ns() + 5'000'000'000LL);
  t.join();
  CHECK(got);
  CHECK(s.last_rx_ns() == 77);
}

TEST_CASE("aligned wait with a spin: a frame in the window starts the tick, none -> window's end") {
  using skein::rt::FrameSignal;
  using skein::rt::TickWake;
  using skein::rt::to_timespec;
  using skein::rt::wait_aligned;
  FrameSignal s;
  const std::int64_t half = 20'000'000, spin = 300'000;  // wide: a loaded CI machine
  s.notify(mono_ns());  // the previous frame: the next is expected one frame (2 x half) later
  const std::int64_t deadline = mono_ns() + 40'000'000;
  std::thread t([&s, deadline] {
    const timespec ts = to_timespec(deadline);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) != 0) {
    }
    s.notify(mono_ns());
  });
  bool by_frame = false;
  const TickWake w = wait_aligned(deadline, half, s, by_frame, spin, s.last_rx_ns());
  t.join();
  CHECK(by_frame);
  CHECK(w.wake_ns >= s.last_rx_ns());
  // No frame: the spin around the expected one ends, then the window's end.
  const std::int64_t d2 = mono_ns() + 30'000'000;
  const skein::rt::AlignedPlan p2 = skein::rt::plan_aligned(d2, half, spin, s.last_rx_ns());
  const TickWake w2 = wait_aligned(d2, half, s, by_frame, spin, s.last_rx_ns());
  CHECK_FALSE(by_frame);
  CHECK(w2.wake_ns >= p2.close_ns);
}
