// The set-point of one drone for a tick, by its supervisor mode (core/supervisor.hpp): what the
// control law (core/formation_law.hpp) is asked to reach before it runs.
//   track       the trajectory's sample at the fleet's trajectory time (no trajectory: the
//               hold point), flown with track_point()
//   form        the follower's slot (leader frame) this tick, flown with follow() (eq. 1-9 and
//               the PIDs of eq. 10-12)
//   hold        the hold point and yaw
//   keep_clear  a point on the line from the other drone, twice the minimum separation away
//               from it, at the drone's own altitude and yaw
//   hover       no law: zero rc streamed (the firmware holds on its own sensors)
//   otherwise   nothing streamed (off, landed, taking off, landing, ...)
// Pure functions on plain structs. Control-loop safe.
#pragma once

#include <cstdint>

#include "skein/core/formation.hpp"
#include "skein/core/formation_law.hpp"
#include "skein/core/supervisor.hpp"
#include "skein/core/trajectory.hpp"

namespace skein::core {

/// How a set-point is flown.
enum class SetpointKind : std::uint8_t {
  none,    // no rc stream
  hover,   // zero rc streamed, no law
  point,   // track_point(target)
  follow,  // follow(leader, slot)
};

/// What the fleet supplies beside the drone's own status.
struct SetpointContext {
  const TrajectorySpec* trajectory = nullptr;  // track: the active trajectory; null = hold point
  double trajectory_time = 0.0;                // s, the supervisor's trajectory clock
  double min_separation_m = 0.5;               // keep_clear
  Slot slot;                                   // form: the follower's slot this tick
};

struct Setpoint {
  SetpointKind kind = SetpointKind::none;
  Target target;  // point
  Slot slot;      // follow
};

/// track: the trajectory's sample, or the hold point without one. Control-loop safe.
Target track_target(const DroneStatus& d, const TrajectorySpec* trajectory, double t) noexcept;
/// hold: the hold point and yaw. Control-loop safe.
Target hold_target(const DroneStatus& d) noexcept;
/// keep_clear: back off along the line from the other drone (d.avoid_point), aiming at twice
/// the minimum separation so that the retreat is brisk (the PID's output grows with that
/// distance); straight back along -yaw when the two coincide. Control-loop safe.
Target keep_clear_target(const DroneStatus& d, double min_separation_m) noexcept;

/// The set-point for d.mode (table above). Control-loop safe.
Setpoint setpoint(const DroneStatus& d, const SetpointContext& c) noexcept;

}  // namespace skein::core
