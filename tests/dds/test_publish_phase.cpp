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

using skein::dds::kSharePollNs;
using skein::dds::next_wake_ns;
using skein::dds::share_due;
using skein::dds::ShareDue;

TEST_CASE("leader share: right after the tick's rc batch and once per tick") {
  const std::int64_t t = 1000 * kMs;
  // The tick's status published and its rc out: now.
  CHECK(share_due(t, t - kP, t) == ShareDue::now);
  // The status published, the rc not yet out (the I/O thread still sending the previous one, or
  // not woken yet): wait for its batch.
  CHECK(share_due(t, t - kP, t - kP) == ShareDue::wait);
  CHECK(share_due(t, t - kP, 0) == ShareDue::wait);
  // The rc of tick t out, the loop's status of t not yet published (still t - P): poll.
  CHECK(share_due(t - kP, t - kP, t) == ShareDue::poll);
  // Already shared: nothing until the next tick.
  CHECK(share_due(t, t, t) == ShareDue::wait);
  // A batch for a later tick than the status (t + P out, status at t, share of t not yet
  // written): the share of t goes now (the status it needs is there), not a poll.
  CHECK(share_due(t, t - kP, t + kP) == ShareDue::now);
  // Nothing yet anywhere.
  CHECK(share_due(0, 0, 0) == ShareDue::wait);
  // No tick seen but a batch (a notify without a published status): poll.
  CHECK(share_due(0, 0, t) == ShareDue::poll);
}

TEST_CASE("leader share: sweep: now only for an unshared tick whose rc is out") {
  for (std::int64_t tick = 0; tick <= 4; ++tick)
    for (std::int64_t shared = 0; shared <= 4; ++shared)
      for (std::int64_t sent = 0; sent <= 4; ++sent) {
        const ShareDue d = share_due(tick * kP, shared * kP, sent * kP);
        INFO("tick " << tick << " shared " << shared << " sent " << sent);
        CHECK((d == ShareDue::now) == (tick > 0 && tick > shared && sent >= tick));
        // Never poll when there is nothing newer than the status to wait for.
        if (sent <= tick) CHECK(d != ShareDue::poll);
        // A poll always ends in a share once the status catches up with the batch.
        if (d == ShareDue::poll)
          CHECK(share_due(sent * kP, shared * kP, sent * kP) == ShareDue::now);
      }
}

TEST_CASE("leader share: the bridge's wake-up: the poll never past the mid-gap publish") {
  const std::int64_t now = 1000 * kMs, mid = now + 10 * kMs;
  CHECK(next_wake_ns(mid, ShareDue::wait, now) == mid);
  CHECK(next_wake_ns(mid, ShareDue::now, now) == mid);
  CHECK(next_wake_ns(mid, ShareDue::poll, now) == now + kSharePollNs);
  CHECK(next_wake_ns(now + kSharePollNs / 2, ShareDue::poll, now) == now + kSharePollNs / 2);
}
