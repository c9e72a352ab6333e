// What the control loop publishes each tick for `status` (and for the daemon's own watchdog,
// STATUS= line and flight-log bookkeeping): one rt::Seqlock per drone plus one for the fleet
// header. The loop is the only writer; readers (the control socket's status provider, the
// daemon's main thread) never block it.
#pragma once

#include <nlohmann/json.hpp>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "skein/daemon/drone_record.hpp"
#include "skein/mocap/source.hpp"
#include "skein/rt/seqlock.hpp"
#include "skein/tello/link.hpp"

namespace skein::daemon {

/// One drone as the loop saw it in its last tick: its DroneRecord (daemon/drone_record.hpp).
using DroneView = DroneRecord;

/// The fleet header. Trivially copyable.
struct FleetView {
  std::uint8_t state = 0;  // core::FleetState
  char formation[48] = {};
  char trajectory[48] = {};
  std::uint64_t tick = 0;    // ticks completed: the loop's heartbeat
  std::int64_t tick_ns = 0;  // the last tick's wake-up (CLOCK_MONOTONIC; the DDS bridge's phase)
  double trajectory_time = 0;
  double formup_left_s = 0;  // the form-up's paths fly this long still (0: none)
  double rate_hz = 0;
  double lateness_p99_us = 0;
  double compute_p99_us = 0;
  double lateness_max_us = 0;
  std::uint64_t overruns = 0;
  std::uint64_t late_wakeups = 0;     // woke more than 10 % of the period late
  std::uint64_t dropped_logs = 0;     // log records not pushed (ring full / tick overflow)
  std::uint64_t dropped_replies = 0;  // replies that could not be delivered
  std::uint64_t rejected_poses = 0;   // over all drones
  bool identifying = false;           // an identification flight is running ...
  std::uint16_t ident_segment = 0;    // ... in this segment ...
  std::uint16_t ident_segments = 0;   // ... of these
  char alert[104] = {};  // the latest identity/telemetry check failure (core::Supervisor::note)
};

class FleetStatus {
 public:
  /// Allocates one slot per drone. Not control-loop safe.
  explicit FleetStatus(std::size_t drones)
      : drones_(std::make_unique<rt::Seqlock<DroneView>[]>(drones)), n_(drones) {}

  std::size_t size() const noexcept { return n_; }
  /// Writer (the loop) only. Control-loop safe.
  void publish(std::size_t i, const DroneView& v) noexcept {
    if (i < n_) drones_[i].store(v);
  }
  void publish(const FleetView& v) noexcept { fleet_.store(v); }
  /// Any thread. Lock-free.
  DroneView drone(std::size_t i) const noexcept { return i < n_ ? drones_[i].load() : DroneView{}; }
  FleetView fleet() const noexcept { return fleet_.load(); }

 private:
  std::unique_ptr<rt::Seqlock<DroneView>[]> drones_;
  std::size_t n_;
  rt::Seqlock<FleetView> fleet_;
};

/// A drone's record as its object in the status JSON: role (from `leader`), link, flight,
/// battery, mocap_age_ms, position, yaw, formation_error_m, mode, reason, retired, setpoint, rc,
/// link_quality {...}, action {...} (the caller adds "name"). Not control-loop safe (allocates).
void to_json(nlohmann::json& j, const DroneRecord& r);

/// The loop's alignment figures (ControlLoop::aligned_ticks / unaligned_ticks).
struct LoopTicks {
  std::uint64_t aligned = 0;
  std::uint64_t unaligned = 0;
};

/// The whole `status` JSON (schema in status.hpp, plus the fields beyond it: tick,
/// trajectory_time_s, loop figures, each drone's mode/reason/setpoint/rc/link_quality/action)
/// from the published views. `names[i]` is drone i's name; `counters` are merged in. With
/// `mocap`: "mocap" {protocol, connected, frames, ping (VRPN)} and each drone's "mocap_body"
/// (and "mocap_body_problem"); with `ticks`: loop.aligned_ticks / unaligned_ticks.
/// Not control-loop safe (allocates).
nlohmann::json status_json(const FleetStatus& status, const std::vector<std::string>& names,
                           const std::vector<std::pair<std::string, std::uint64_t>>& counters,
                           const mocap::SourceStats* mocap = nullptr,
                           const LoopTicks* ticks = nullptr);

}  // namespace skein::daemon
