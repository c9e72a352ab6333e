// The DDS bridge's publish phase (dds/publish_phase.hpp): half a loop period after a tick, the
// first such point at or after now, at least dds.publish_divisor periods after the last publish.
#include <catch2/catch.hpp>

#include <cstdint>

#include "skein/dds/publish_phase.hpp"

using skein::dds::next_publish_ns;

namespace {
constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kP = 20 * kMs;  // 50 Hz
}  // namespace

TEST_CASE("publish phase: half a period after the tick, in the loop's idle gap") {
  const std::int64_t t = 1000 * kMs;
  // The bridge sees a new tick right after it (the loop's record()): it waits to mid-gap.
  CHECK(next_publish_ns(t, false, t + 1 * kMs, kP, 1) == t + 10 * kMs);
  // Just published that tick at mid-gap: the next tick's mid-gap, one period on.
  CHECK(next_publish_ns(t, true, t + 10 * kMs, kP, 1) == t + 30 * kMs);
  // Divisor 3: three periods on.
  CHECK(next_publish_ns(t, true, t + 10 * kMs, kP, 3) == t + 70 * kMs);
  // Woken late (after mid-gap) for an unpublished tick: the next phase point, never "now".
  CHECK(next_publish_ns(t, false, t + 10 * kMs + 1, kP, 1) == t + 30 * kMs);
  CHECK(next_publish_ns(t, false, t + 10 * kMs, kP, 1) == t + 10 * kMs);  // exactly on it: now
  // The loop stalled (no new tick for long): the first phase point ahead, never a burst.
  CHECK(next_publish_ns(t, true, t + 95 * kMs, kP, 1) == t + 110 * kMs);
  CHECK(next_publish_ns(t, true, t + 95 * kMs, kP, 8) == t + 170 * kMs);
  // No tick yet: poll half a period on.
  CHECK(next_publish_ns(0, false, 5 * kMs, kP, 1) == 15 * kMs);
  // Bad arguments do not divide by zero or go backwards.
  CHECK(next_publish_ns(t, true, t, 0, 0) > t);
  CHECK(next_publish_ns(t, true, t, -5, -1) > t);
}

TEST_CASE("publish phase: sweep: always ahead, always on the phase, at least divisor periods") {
  for (const std::int64_t p : {kP, 10 * kMs, std::int64_t{33'333'333}, std::int64_t{1'000'000}})
    for (const int div : {1, 2, 5})
      for (const bool published : {false, true})
        for (std::int64_t now_off = 0; now_off <= 5 * p; now_off += p / 7 + 1) {
          const std::int64_t t = 7 * p + 12345;
          const std::int64_t now = t + now_off;
          const std::int64_t next = next_publish_ns(t, published, now, p, div);
          CHECK(next >= now);                    // never in the past
          CHECK((next - (t + p / 2)) % p == 0);  // on the phase: mid-gap of a tick
          CHECK(next - (t + p / 2) >= (published ? div * p : 0));  // at least divisor periods on
          CHECK(next - now <= (published ? div * p + p / 2 : p));  // and the first such point
        }
}
