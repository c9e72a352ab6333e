// The daemon's face towards systemd: sd_notify without libsystemd (READY, STATUS, WATCHDOG,
// STOPPING, RELOADING sent as one datagram to $NOTIFY_SOCKET), the watchdog decision (ping only
// while the control loop's heartbeat advances) and the spdlog setup (journald priorities under
// systemd, a colour pattern on a terminal).
//
// Nothing here is control-loop safe: notify() makes syscalls and reads the environment. Call it
// from the daemon's main or timer thread; the loop only bumps a heartbeat counter that the
// Watchdog below reads.
#pragma once

#include <spdlog/common.h>
#include <spdlog/formatter.h>

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

namespace skein::daemon::service {

/// Sends `state` (e.g. "READY=1", or several "K=V" lines joined by '\n') to $NOTIFY_SOCKET
/// ("/path" or "@abstract"). True when sent; false (and nothing happens) when NOTIFY_SOCKET is
/// unset, malformed (not absolute, not '@', too long) or the send fails. Never throws.
/// Not control-loop safe (syscalls).
bool notify(std::string_view state) noexcept;

bool ready() noexcept;                        // "READY=1"
bool status(std::string_view text) noexcept;  // "STATUS=<text>" (newlines become spaces)
bool watchdog() noexcept;                     // "WATCHDOG=1"
bool stopping() noexcept;                     // "STOPPING=1"
bool reloading() noexcept;                    // "RELOADING=1" + "MONOTONIC_USEC=<now>"

/// The watchdog period systemd expects pings within: $WATCHDOG_USEC (positive integer), and only
/// when $WATCHDOG_PID is unset or equals getpid(). nullopt when the watchdog is off or the
/// variables are malformed.
std::optional<std::chrono::microseconds> watchdog_interval() noexcept;

/// Decides when to send WATCHDOG=1: only while the control loop proves itself alive by
/// advancing its heartbeat counter. Pure (time injected); the daemon calls update() from a
/// timer thread (every ~50-100 ms) with the loop's published tick counter and the monotonic time.
class Watchdog {
 public:
  /// `ping_period`: at most one ping per period (systemd advice: half of WATCHDOG_USEC).
  /// `stall_after`: the loop counts as stalled when its heartbeat has not advanced for longer.
  Watchdog(std::chrono::nanoseconds ping_period, std::chrono::nanoseconds stall_after) noexcept;

  /// Period = interval/2, stall_after = interval/4 (WatchdogSec=2: ping every 1 s, stop after
  /// 0.5 s without a tick, so systemd acts at most ~2 s after the stall).
  static Watchdog for_interval(std::chrono::microseconds interval) noexcept;

  /// Feeds the latest heartbeat value; true when a WATCHDOG=1 should be sent now. The first
  /// observation is only a baseline: the heartbeat must advance before the first ping.
  bool update(std::uint64_t heartbeat, std::chrono::nanoseconds now) noexcept;

  /// True when the last update() saw a heartbeat advance within stall_after.
  bool healthy() const noexcept { return healthy_; }

 private:
  std::chrono::nanoseconds period_;
  std::chrono::nanoseconds stall_after_;
  bool seen_ = false;
  bool advanced_ = false;
  bool healthy_ = false;
  bool pinged_ = false;
  std::uint64_t last_value_ = 0;
  std::chrono::nanoseconds last_advance_{0};
  std::chrono::nanoseconds last_ping_{0};
};

/// True when stderr goes to systemd (JOURNAL_STREAM or INVOCATION_ID set).
bool under_systemd() noexcept;

/// sd-daemon priority for a spdlog level: critical 2, error 3, warn 4, info 6, debug/trace 7.
int sd_priority(spdlog::level::level_enum level) noexcept;

/// The formatter setup_logging() uses. systemd: "<N>[logger] message" (no timestamp; journald
/// stamps and reads the <N> priority). Terminal: "[2026-12-12 14:50:00.123] [info] [logger] msg"
/// with the level coloured.
std::unique_ptr<spdlog::formatter> make_formatter(bool systemd);

/// Installs a stderr logger named "skeind" (or `name`) as spdlog's default, formatted for
/// under_systemd(). Call once at startup, before any thread logs. Not control-loop safe.
void setup_logging(spdlog::level::level_enum level = spdlog::level::info,
                   const std::string& name = "skeind");

}  // namespace skein::daemon::service
