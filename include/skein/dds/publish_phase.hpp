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

/// When the leader share goes out (issue 15: the remote leader's latency). The share is the one
/// sample another daemon's followers fly on, so it does not wait for the mid-gap phase above: it
/// is written once per loop tick, right after that tick's rc batch went out (FleetIo's
/// rc_sent_tick_ns(), told on the I/O thread) and the loop published the tick's status (the
/// share carries the leader's record and the fleet header of that tick). With
///   tick_ns   the latest published tick's wake-up (FleetView::tick_ns; 0: none yet),
///   shared_ns the tick_ns the last share was written for (0: none),
///   sent_ns   FleetIo::rc_sent_tick_ns() (the notified tick whose rc batch is out; 0: none):
///   now   when tick_ns > shared_ns and sent_ns >= tick_ns  (a new tick, its rc out)
///   poll  when sent_ns > tick_ns and sent_ns > shared_ns  (a newer tick's rc is out, its status
///         not yet published: the loop publishes it microseconds after its notify, so the
///         bridge looks again after kSharePollNs, never later than the mid-gap phase)
///   wait  otherwise (the next rc batch tells the bridge).
enum class ShareDue : std::uint8_t { wait, now, poll };

/// How long the bridge waits before it looks again for a status not yet published (ShareDue::poll).
inline constexpr std::int64_t kSharePollNs = 100'000;

/// The rule above. Not control-loop safe (the bridge thread's; it never runs in the loop).
ShareDue share_due(std::int64_t tick_ns, std::int64_t shared_ns, std::int64_t sent_ns) noexcept;

/// The bridge thread's next wake-up: the mid-gap publish time `next_publish` (next_publish_ns),
/// or `now + kSharePollNs` when that is sooner and the share is `poll`. Not control-loop safe.
std::int64_t next_wake_ns(std::int64_t next_publish, ShareDue due, std::int64_t now_ns) noexcept;

}  // namespace skein::dds
