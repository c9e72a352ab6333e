// Per-mode set-points (see setpoint.hpp).
#include "skein/core/setpoint.hpp"

#include <cmath>

namespace skein::core {

Target track_target(const DroneStatus& d, const TrajectorySpec* trajectory, double t) noexcept {
  Target target;
  if (trajectory != nullptr) {
    const TrajectoryPoint p = sample(*trajectory, t);
    target.position = p.position;
    target.yaw = p.yaw;
    target.velocity = p.velocity;
    target.acceleration = p.acceleration;
    target.yaw_rate = p.yaw_rate;
  } else {
    target = hold_target(d);
  }
  return target;
}

Target hold_target(const DroneStatus& d) noexcept {
  Target target;
  target.position = d.hold_position;
  target.yaw = d.hold_yaw;
  return target;
}

Target keep_clear_target(const DroneStatus& d, double min_separation_m) noexcept {
  Vec3 away = d.position - d.avoid_point;
  away.z() = 0.0;
  const double n = away.norm();
  away = n > 1e-6 ? Vec3(away / n) : Vec3(-std::cos(d.yaw), -std::sin(d.yaw), 0);
  Target target;
  target.position = d.avoid_point + away * (2.0 * min_separation_m);
  target.position.z() = d.position.z();
  target.yaw = d.yaw;
  return target;
}

Setpoint setpoint(const DroneStatus& d, const SetpointContext& c) noexcept {
  Setpoint s;
  switch (d.mode) {
    case DroneMode::track:
      s.kind = SetpointKind::point;
      s.target = track_target(d, c.trajectory, c.trajectory_time);
      break;
    case DroneMode::form:
      s.kind = SetpointKind::follow;
      s.slot = c.slot;
      break;
    case DroneMode::hold:
      s.kind = SetpointKind::point;
      s.target = hold_target(d);
      break;
    case DroneMode::keep_clear:
      s.kind = SetpointKind::point;
      s.target = keep_clear_target(d, c.min_separation_m);
      break;
    case DroneMode::hover:
      s.kind = SetpointKind::hover;
      break;
    default:
      break;
  }
  return s;
}

}  // namespace skein::core
