// When the DDS bridge publishes (issue 15: the loop's timing figures must not change with the
// bridge on). Pure arithmetic, no Cyclone, no clock (unit-tested in tests/dds).
//
// The bridge's writes (and the loopback sends Cyclone makes of them) are phase-locked to the
// loop: half a loop period after a tick's wake-up, i.e. after the tick's rc batch went out and
// well before the next tick's frame -> rc chain starts. A free-running timer of its own drifts
// across the tick and, every few seconds, lands on the frame -> rc chain: a third runnable thread
// on a 2-core machine beside the receiver, the loop and the asio thread (the p99 of wake -> first
// rc grew by tens of us with the bridge on).
//
//   base = tick_ns + period / 2
//   next = base + k * period,  k = max(k_min, ceil((now - base) / period)),
//   k_min = divisor when the tick at tick_ns was published already, 0 when it was not
// so the next publish is the first phase point at or after `now` at least `divisor` periods
// after the last one (dds.publish_divisor). No tick seen yet (tick_ns <= 0): now + period / 2.
#pragma once

#include <cstdint>

namespace skein::dds {

/// The bridge's next publish time (CLOCK_MONOTONIC ns) by the rule above. `period_ns` is the loop
/// period (> 0; <= 0 is taken as 1 ns), `divisor` dds.publish_divisor (< 1 is taken as 1).
/// Not control-loop safe (the bridge thread's; it never runs in the loop).
std::int64_t next_publish_ns(std::int64_t tick_ns, bool published, std::int64_t now_ns,
                             std::int64_t period_ns, int divisor) noexcept;

}  // namespace skein::dds
