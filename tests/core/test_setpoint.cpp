// core::setpoint: the set-point of each drone mode (core/setpoint.hpp).
#include <catch2/catch.hpp>

#include <cmath>

#include "skein/core/setpoint.hpp"

using namespace skein;
using core::DroneMode;
using core::SetpointKind;

namespace {
core::DroneStatus drone(DroneMode m) {
  core::DroneStatus d;
  d.mode = m;
  d.position = core::Vec3(1.0, 2.0, 1.5);
  d.yaw = 0.5;
  d.hold_position = core::Vec3(-1.0, 0.5, 1.2);
  d.hold_yaw = -0.25;
  d.avoid_point = core::Vec3(1.0, 1.0, 1.0);  // 1 m in -y of the drone
  return d;
}
}  // namespace

TEST_CASE("setpoint: every drone mode has its kind and target") {
  core::TrajectorySpec hover;
  hover.kind = core::TrajectoryKind::hover;
  hover.center = core::Vec3(0.5, -0.5, 1.0);
  hover.yaw = 0.75;
  core::SetpointContext c;
  c.trajectory = &hover;
  c.trajectory_time = 3.0;
  c.min_separation_m = 0.6;
  c.slot = core::Slot{-1.0, 0.5, 0.2, 0.1};
  const DroneMode all[] = {DroneMode::off,        DroneMode::takeoff, DroneMode::track,
                           DroneMode::form,       DroneMode::hover,   DroneMode::hold,
                           DroneMode::keep_clear, DroneMode::land,    DroneMode::emergency};
  for (const DroneMode m : all) {
    INFO("mode " << core::to_string(m));
    const core::DroneStatus d = drone(m);
    const core::Setpoint s = core::setpoint(d, c);
    switch (m) {
      case DroneMode::track:
        REQUIRE(s.kind == SetpointKind::point);
        CHECK((s.target.position - hover.center).norm() < 1e-9);
        CHECK(s.target.yaw == Approx(0.75));
        break;
      case DroneMode::form:
        REQUIRE(s.kind == SetpointKind::follow);
        CHECK(s.slot.lx == -1.0);
        CHECK(s.slot.ly == 0.5);
        CHECK(s.slot.dz == 0.2);
        CHECK(s.slot.dyaw == 0.1);
        break;
      case DroneMode::hold:
        REQUIRE(s.kind == SetpointKind::point);
        CHECK((s.target.position - d.hold_position).norm() < 1e-12);
        CHECK(s.target.yaw == -0.25);
        CHECK(s.target.velocity.norm() == 0.0);
        break;
      case DroneMode::keep_clear:
        REQUIRE(s.kind == SetpointKind::point);
        // away from the other drone (+y), twice the separation from it, own altitude and yaw
        CHECK((s.target.position - core::Vec3(1.0, 1.0 + 1.2, 1.5)).norm() < 1e-9);
        CHECK(s.target.yaw == 0.5);
        break;
      case DroneMode::hover:
        CHECK(s.kind == SetpointKind::hover);
        break;
      default:  // off, takeoff, land, emergency: nothing streamed
        CHECK(s.kind == SetpointKind::none);
        break;
    }
  }
}

TEST_CASE("setpoint: track without a trajectory holds, keep_clear on the other drone backs off") {
  core::SetpointContext c;
  c.min_separation_m = 0.5;
  const core::Setpoint t = core::setpoint(drone(DroneMode::track), c);
  REQUIRE(t.kind == SetpointKind::point);
  CHECK((t.target.position - core::Vec3(-1.0, 0.5, 1.2)).norm() < 1e-12);
  CHECK(t.target.yaw == -0.25);
  core::DroneStatus d = drone(DroneMode::keep_clear);
  d.avoid_point = core::Vec3(1.0, 2.0, 0.3);  // straight below: back off along -heading
  const core::Target k = core::keep_clear_target(d, 0.5);
  CHECK((k.position - core::Vec3(1.0 - std::cos(0.5), 2.0 - std::sin(0.5), 1.5)).norm() < 1e-9);
}

TEST_CASE("setpoint: track follows a moving trajectory's sample, velocity and yaw rate") {
  core::TrajectorySpec circle;
  circle.kind = core::TrajectoryKind::circle;
  circle.center = core::Vec3(0, 0, 1.0);
  circle.radius = 1.0;
  circle.speed = 0.5;
  core::SetpointContext c;
  c.trajectory = &circle;
  c.trajectory_time = 10.0;
  const core::Target t = core::setpoint(drone(DroneMode::track), c).target;
  const core::TrajectoryPoint p = core::sample(circle, 10.0);
  CHECK((t.position - p.position).norm() < 1e-12);
  CHECK((t.velocity - p.velocity).norm() < 1e-12);
  CHECK(t.velocity.norm() > 0.1);
  CHECK(t.yaw == p.yaw);
  CHECK(t.yaw_rate == p.yaw_rate);
}
