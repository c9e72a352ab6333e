// One drone's output of one control-loop tick, made once per drone per tick (daemon/
// tick_record.hpp) and then published for `status` (FleetStatus, one seqlock per drone),
// logged (the flight logger writes its ticks.csv row from it, inside a LogRecord of type tick)
// and serialised (the status JSON's drone object, daemon/fleet_status.hpp status_json).
// Trivially copyable, fixed size.
#pragma once

#include <cstdint>
#include <type_traits>

#include "skein/core/drone_link.hpp"
#include "skein/core/supervisor.hpp"
#include "skein/tello/fleet_io.hpp"
#include "skein/tello/link.hpp"

namespace skein::daemon {

struct DroneRecord {
  core::DroneMode mode{};  // value-initialised (0) until the first tick, as published
  core::Reason reason{};
  core::LinkState link{};
  core::FlightStatus flight{};
  bool leader = false;
  bool retired = false;
  bool pose_ok = false;            // an accepted, fresh pose (ticks.csv mocap_valid)
  int battery = -1;                // percent, -1 unknown
  double mocap_age_s = -1;         // -1: never seen
  double position[3] = {0, 0, 0};  // world, m
  double yaw = 0;
  double velocity[3] = {0, 0, 0};  // world, m/s (the supervisor's low-passed estimate)
  double setpoint[3] = {0, 0, 0};  // the law's desired position; the position when no law runs
  double setpoint_yaw = 0;         // the law's desired yaw; the yaw when no law runs
  double setpoint_ahead_s = 0;     // the set-point is for this long after the tick (predictor)
  double formation_error = 0;      // m (eq. 5), 0 for the leader
  std::int8_t rc[4] = {0, 0, 0, 0};
  std::uint64_t rejected_poses = 0;
  tello::LinkQuality quality;  // the drone's link quality (tello::Link::quality)
  tello::ActionStatus action;  // its last action and how it ended (error kind and text)
  // Identity (issue 13): address ("" unresolved), reported serial, verdict (fleet_io.hpp).
  char address[16] = {};
  char serial[tello::kMaxSerial + 1] = {};
  tello::Identity identity = tello::Identity::unchecked;
};
static_assert(std::is_trivially_copyable_v<DroneRecord>);

}  // namespace skein::daemon
