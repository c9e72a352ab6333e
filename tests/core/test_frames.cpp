// Tests of core/frames: eq. 7-9.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "skein/core/frames.hpp"

using namespace skein::core;

TEST_CASE("world_to_body: a drone facing +y sees world +x on its right", "[frames]") {
  const Vec2 b = world_to_body(Vec2(1.0, 0.0), M_PI / 2);
  CHECK(b.x() == Approx(0.0).margin(1e-12));
  CHECK(b.y() == Approx(-1.0));                            // body y is left, so -1 is right
  const Vec2 w = body_to_world(Vec2(1.0, 0.0), M_PI / 2);  // its forward is world +y
  CHECK(w.x() == Approx(0.0).margin(1e-12));
  CHECK(w.y() == Approx(1.0));
}

TEST_CASE("world_to_body and body_to_world are inverse, 3-D keeps z", "[frames]") {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-5.0, 5.0);
  for (int i = 0; i < 500; ++i) {
    const double yaw = u(rng);
    const Vec2 v(u(rng), u(rng));
    CHECK((body_to_world(world_to_body(v, yaw), yaw) - v).norm() < 1e-12);
    CHECK((world_to_body(body_to_world(v, yaw), yaw) - v).norm() < 1e-12);
    CHECK(world_to_body(v, yaw).norm() == Approx(v.norm()));
    const Vec3 v3(u(rng), u(rng), u(rng));
    const Vec3 b3 = world_to_body(v3, yaw);
    CHECK(b3.z() == v3.z());
    CHECK((body_to_world(b3, yaw) - v3).norm() < 1e-12);
    // The same rotation as an Eigen quaternion about +z (inverse).
    CHECK((quat_from_yaw(yaw).conjugate() * v3 - b3).norm() < 1e-12);
  }
}

TEST_CASE("eq. 9 equals eq. 7 minus eq. 8 for random states", "[frames]") {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-5.0, 5.0);
  for (int i = 0; i < 500; ++i) {
    const double yaw = u(rng);
    const Vec2 desired(u(rng), u(rng)), actual(u(rng), u(rng));
    const Vec2 e9 = body_frame_error(desired, actual, yaw);
    const Vec2 e78 = world_to_body(desired, yaw) - world_to_body(actual, yaw);
    CHECK((e9 - e78).norm() < 1e-12);
    // The homogeneous transform maps the vehicle's own position to the body origin.
    const Eigen::Vector3d o = world_to_body_transform(actual, yaw) * actual.homogeneous();
    CHECK(o.head<2>().norm() < 1e-12);
    CHECK(o.z() == 1.0);
  }
  CHECK(body_frame_error(Vec2(1, 1), Vec2(1, 1), 0.7).norm() < 1e-15);
}

TEST_CASE("leader-frame points: eq. 2 plus height, and back", "[frames]") {
  std::mt19937 rng(6);
  std::uniform_real_distribution<double> u(-5.0, 5.0);
  for (int i = 0; i < 200; ++i) {
    const Pose leader = make_pose(Vec3(u(rng), u(rng), u(rng)), quat_from_yaw(u(rng)));
    const Vec3 w(u(rng), u(rng), u(rng));
    const Vec3 l = to_leader_frame(leader, w);
    CHECK((from_leader_frame(leader, l) - w).norm() < 1e-12);
    CHECK(l.z() == Approx(w.z() - leader.position.z()));
    // x/y equal eq. 9's body error of the point seen from the leader.
    const Vec2 e = body_frame_error(w.head<2>(), leader.position.head<2>(), leader.yaw);
    CHECK((l.head<2>() - e).norm() < 1e-12);
  }
  // A point 1 m behind a leader facing +y is at world -y.
  const Pose facing_y = make_pose(Vec3(0, 0, 1), quat_from_yaw(M_PI / 2));
  const Vec3 behind = from_leader_frame(facing_y, Vec3(-1, 0, 0.5));
  CHECK(behind.x() == Approx(0.0).margin(1e-12));
  CHECK(behind.y() == Approx(-1.0));
  CHECK(behind.z() == Approx(1.5));
}
