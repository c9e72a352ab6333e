// FrameSignal: the mocap thread's "new frame" wake-up for an aligned control loop.
#include <catch2/catch.hpp>

#include <time.h>

#include <atomic>
#include <thread>

#include "skein/rt/frame_signal.hpp"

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
