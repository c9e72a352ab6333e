// Leader reference trajectories as pure functions of time.
//
// sample(spec, t) (t in s since the trajectory started; t < 0 or non-finite is t = 0):
//  - hover: `center`, at rest, yaw = `yaw`.
//  - waypoints: straight segments from waypoint to waypoint, stopping at each one; along a
//    segment the speed rises smoothly (min-jerk shaped, over ramp_s) to at most `speed`,
//    cruises, and falls smoothly to zero; after the last waypoint it holds there. No waypoints:
//    hover at `center`; one waypoint: hover there.
//  - circle: centre `center`, `radius`, counter-clockwise from center + (radius, 0, 0) (clockwise
//    for speed < 0); the angular rate ramps smoothly from 0 to speed/radius over ramp_s, so the
//    velocity starts at zero and is continuous; after the ramp the period is 2 pi radius / |speed|.
//  - figure8: lemniscate of Gerono around `center`, half-width a = radius:
//      p(theta) = center + a (sin theta, sin theta cos theta, 0),
//    starting at the centre crossing; theta's rate ramps like the circle's, up to
//    |speed| / (a sqrt 2), so `speed` is the largest path speed (reached at the crossing).
// yaw_along_path: yaw faces the direction of travel (circle/figure-8: the tangent, with its
// rate; waypoints: the current segment's direction, yaw_rate 0); otherwise yaw = `yaw`.
// A degenerate spec (radius <= 0, speed 0, non-finite numbers) hovers at its start point.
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
  Vec3 center = Vec3(0, 0, 1.0);  // hover point / circle and figure-8 centre (m)
  double radius = 1.0;            // circle radius; figure-8 half-width (m)
  double speed = 0.5;             // path speed (m/s): circle tangential, waypoint limit
  std::vector<Vec3> waypoints;    // waypoints kind
  bool yaw_along_path = false;    // false: hold `yaw`; true: face the direction of travel
  double yaw = 0.0;               // fixed yaw (rad)
  double ramp_s = 2.0;            // smooth speed ramp-in from rest (s), so velocity is continuous
};

/// A reference sample.
struct TrajectoryPoint {
  Vec3 position = Vec3::Zero();
  Vec3 velocity = Vec3::Zero();
  Vec3 acceleration = Vec3::Zero();  // for the model's feed-forward (core/formation_law.hpp)
  double yaw = 0.0;
  double yaw_rate = 0.0;
};

/// The reference at time t (see the header comment). Allocation-free, O(number of waypoints):
/// control-loop safe.
TrajectoryPoint sample(const TrajectorySpec& spec, double t) noexcept;

/// The duration of a waypoints trajectory (0 for others, which run forever). Control-loop safe.
double duration(const TrajectorySpec& spec) noexcept;

}  // namespace skein::core
