// Leader reference trajectories as pure functions of time.
#pragma once

#include <string>
#include <vector>

#include "skein/core/geometry.hpp"

namespace skein::core {

enum class TrajectoryKind { hover, waypoints, circle, figure8 };

/// Parameters of a reference trajectory, as the config describes it.
struct TrajectorySpec {
  std::string name;
  TrajectoryKind kind = TrajectoryKind::hover;
  Vec3 center = Vec3(0, 0, 1.0);   // hover point / circle and figure-8 centre (m)
  double radius = 1.0;             // circle radius; figure-8 half-width (m)
  double speed = 0.5;              // path speed (m/s): circle tangential, waypoint limit
  std::vector<Vec3> waypoints;     // waypoints kind
  bool yaw_along_path = false;     // false: hold `yaw`; true: face the direction of travel
  double yaw = 0.0;                // fixed yaw (rad)
  double ramp_s = 2.0;             // smooth speed ramp-in from rest (s), so velocity is continuous
};

/// A reference sample.
struct TrajectoryPoint {
  Vec3 position = Vec3::Zero();
  Vec3 velocity = Vec3::Zero();
  double yaw = 0.0;
  double yaw_rate = 0.0;
};

}  // namespace skein::core
