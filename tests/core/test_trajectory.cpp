// Tests of core/trajectory: continuity, velocity = d/dt position, acceleration = d/dt velocity,
// speed limit, circle geometry.
#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "skein/core/trajectory.hpp"

using namespace skein::core;

namespace {
TrajectorySpec spec(TrajectoryKind k) {
  TrajectorySpec s;
  s.kind = k;
  s.center = Vec3(0.5, -0.5, 1.2);
  s.radius = 1.0;
  s.speed = 0.5;
  s.ramp_s = 2.0;
  return s;
}
TrajectorySpec waypoint_spec() {
  TrajectorySpec s = spec(TrajectoryKind::waypoints);
  s.waypoints = {Vec3(0, 0, 1), Vec3(2, 0, 1), Vec3(2, 0.3, 1.5), Vec3(-1, 1, 1)};
  s.speed = 0.6;
  s.ramp_s = 1.5;
  return s;
}

// Position/velocity continuity, velocity vs central difference, speed limit, yaw rate vs yaw.
void check_smooth(const TrajectorySpec& s, double t_end) {
  const double dt = 1e-3, h = 1e-5;
  const double vmax = std::abs(s.speed);
  TrajectoryPoint prev = sample(s, 0.0);
  CHECK(prev.velocity.norm() == 0.0);  // every kind starts at rest
  for (double t = dt; t <= t_end; t += dt) {
    const TrajectoryPoint p = sample(s, t);
    INFO("t " << t);
    CHECK((p.position - prev.position).norm() <= vmax * dt * 1.0001 + 1e-12);
    CHECK((p.velocity - prev.velocity).norm() <= 2.0 * dt);  // bounded acceleration
    CHECK(p.velocity.norm() <= vmax * (1 + 1e-9));
    const Vec3 fd = (sample(s, t + h).position - sample(s, t - h).position) / (2 * h);
    CHECK((fd - p.velocity).norm() < 1e-6);
    const Vec3 afd = (sample(s, t + h).velocity - sample(s, t - h).velocity) / (2 * h);
    CHECK((afd - p.acceleration).norm() < 1e-4);  // acceleration = d/dt velocity
    const double yaw_fd = wrap_angle(sample(s, t + h).yaw - sample(s, t - h).yaw) / (2 * h);
    if (s.kind != TrajectoryKind::waypoints) {
      CHECK(p.yaw_rate == Approx(yaw_fd).margin(1e-5));
      CHECK(std::abs(wrap_angle(p.yaw - prev.yaw)) < 0.01);  // yaw continuous
    }
    CHECK(p.yaw > -M_PI);
    CHECK(p.yaw <= M_PI);
    prev = p;
  }
}
}  // namespace

TEST_CASE("hover holds the centre and the yaw", "[trajectory]") {
  TrajectorySpec s = spec(TrajectoryKind::hover);
  s.yaw = 0.7;
  for (double t : {0.0, 1.0, 100.0, -5.0}) {
    const TrajectoryPoint p = sample(s, t);
    CHECK(p.position == s.center);
    CHECK(p.velocity.norm() == 0.0);
    CHECK(p.yaw == Approx(0.7));
  }
}

TEST_CASE("circle: smooth ramp-in, radius, speed and period", "[trajectory]") {
  for (bool along : {false, true}) {
    for (double speed : {0.5, -0.8}) {
      TrajectorySpec s = spec(TrajectoryKind::circle);
      s.yaw_along_path = along;
      s.speed = speed;
      check_smooth(s, 20.0);
      const double period = 2 * M_PI * s.radius / std::abs(speed);
      for (double t = 0.0; t < 30.0; t += 0.37) {
        const TrajectoryPoint p = sample(s, t);
        CHECK((p.position - s.center).norm() == Approx(s.radius));
        CHECK(p.position.z() == s.center.z());
        if (t >= s.ramp_s) {
          CHECK(p.velocity.norm() == Approx(std::abs(speed)));
          CHECK((sample(s, t + period).position - p.position).norm() < 1e-9);
          if (along) {  // facing the direction of travel
            CHECK(std::cos(p.yaw) == Approx(p.velocity.x() / std::abs(speed)).margin(1e-9));
            CHECK(std::sin(p.yaw) == Approx(p.velocity.y() / std::abs(speed)).margin(1e-9));
          }
        }
      }
      // Starts at centre + (radius, 0, 0); counter-clockwise for speed > 0.
      CHECK((sample(s, 0.0).position - (s.center + Vec3(s.radius, 0, 0))).norm() < 1e-12);
      CHECK((sample(s, 0.5).velocity.y() > 0) == (speed > 0));  // near theta = 0
    }
  }
}

TEST_CASE("figure-8: smooth, bounded by speed, crosses the centre", "[trajectory]") {
  for (bool along : {false, true}) {
    TrajectorySpec s = spec(TrajectoryKind::figure8);
    s.yaw_along_path = along;
    s.speed = 0.7;
    check_smooth(s, 30.0);
    CHECK((sample(s, 0.0).position - s.center).norm() < 1e-12);
    double max_x = 0, max_speed = 0;
    for (double t = 0; t < 40.0; t += 0.01) {
      const TrajectoryPoint p = sample(s, t);
      max_x = std::max(max_x, std::abs(p.position.x() - s.center.x()));
      max_speed = std::max(max_speed, p.velocity.norm());
      CHECK(std::abs(p.position.y() - s.center.y()) <= s.radius / 2 + 1e-12);
    }
    CHECK(max_x == Approx(s.radius).epsilon(1e-3));     // half-width
    CHECK(max_speed == Approx(s.speed).epsilon(1e-3));  // reached at the crossing
  }
}

TEST_CASE("waypoints: straight, smooth, speed-limited, stop at each point and at the end",
          "[trajectory]") {
  const TrajectorySpec s = waypoint_spec();
  const double T = duration(s);
  REQUIRE(T > 0.0);
  check_smooth(s, T + 1.0);
  CHECK(sample(s, 0.0).position == s.waypoints[0]);
  CHECK((sample(s, T).position - s.waypoints.back()).norm() < 1e-12);
  CHECK(sample(s, T + 5.0).velocity.norm() == 0.0);
  CHECK((sample(s, T + 5.0).position - s.waypoints.back()).norm() < 1e-12);
  // It passes each waypoint at rest: the closest sample to each waypoint is slow.
  for (std::size_t i = 1; i + 1 < s.waypoints.size(); ++i) {
    double best = 1e9, speed_there = 0;
    for (double t = 0; t <= T; t += 1e-3) {
      const TrajectoryPoint p = sample(s, t);
      const double d = (p.position - s.waypoints[i]).norm();
      if (d < best) {
        best = d;
        speed_there = p.velocity.norm();
      }
    }
    CHECK(best < 1e-6);
    CHECK(speed_there < 1e-3);
  }
  // The long first leg reaches the limit and cruises at it.
  CHECK(sample(s, 2.0).velocity.norm() == Approx(0.6));
  CHECK(sample(s, 2.0).position.y() == 0.0);
  // Points stay on the straight segments: the first leg is along +x.
  for (double t = 0; t < 3.0; t += 0.1) CHECK(sample(s, t).position.y() == 0.0);
  // yaw_along_path faces each segment.
  TrajectorySpec a = s;
  a.yaw_along_path = true;
  CHECK(sample(a, 1.0).yaw == Approx(0.0));
  CHECK(sample(a, T - 1.0).yaw == Approx(std::atan2(0.7, -3.0)));
}

TEST_CASE("degenerate specs hover instead of producing NaN", "[trajectory]") {
  TrajectorySpec c = spec(TrajectoryKind::circle);
  c.radius = 0.0;
  CHECK(sample(c, 3.0).position.allFinite());
  CHECK(sample(c, 3.0).velocity.norm() == 0.0);
  TrajectorySpec f = spec(TrajectoryKind::figure8);
  f.speed = 0.0;
  CHECK(sample(f, 3.0).position == f.center);
  TrajectorySpec w = spec(TrajectoryKind::waypoints);
  CHECK(sample(w, 3.0).position == w.center);  // no waypoints
  w.waypoints = {Vec3(1, 2, 3)};
  CHECK(sample(w, 3.0).position == Vec3(1, 2, 3));
  w.waypoints.push_back(Vec3(std::nan(""), 0, 0));
  CHECK(sample(w, 3.0).position.allFinite());
  TrajectorySpec r = waypoint_spec();
  r.ramp_s = 0.0;  // raised to a small ramp: still finite and stopping at the end
  CHECK(sample(r, duration(r) + 1).position == r.waypoints.back());
  CHECK(sample(spec(TrajectoryKind::circle), std::nan("")).position ==
        sample(spec(TrajectoryKind::circle), 0.0).position);
}
