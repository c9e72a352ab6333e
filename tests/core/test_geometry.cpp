// Tests of core/geometry: yaw extraction, Y-up -> Z-up conversion, round trips, wrap_angle.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "skein/core/geometry.hpp"

using namespace skein::core;

namespace {
Quat ypr(double yaw, double pitch, double roll) {
  return Quat(Eigen::AngleAxisd(yaw, Vec3::UnitZ()) * Eigen::AngleAxisd(pitch, Vec3::UnitY()) *
              Eigen::AngleAxisd(roll, Vec3::UnitX()));
}
double angle_diff(double a, double b) {
  return std::abs(wrap_angle(a - b));
}
}  // namespace

TEST_CASE("yaw_of recovers the yaw of random Z-up orientations", "[geometry]") {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> yaw(-M_PI, M_PI), tilt(-1.2, 1.2);
  for (int i = 0; i < 1000; ++i) {
    const double y = yaw(rng);
    const Quat q = ypr(y, tilt(rng), tilt(rng));
    CHECK(angle_diff(yaw_of(q), y) < 1e-9);
    // q and -q are the same rotation.
    CHECK(angle_diff(yaw_of(Quat(-q.w(), -q.x(), -q.y(), -q.z())), y) < 1e-9);
    CHECK(angle_diff(yaw_of(quat_from_yaw(y)), y) < 1e-12);
  }
}

TEST_CASE("yaw_of stays above -pi even for a -0.0 numerator", "[geometry]") {
  // w = x = -0.0, z = 1: a rotation by pi about z; atan2(-0.0, -1) alone would give -pi.
  const double y = yaw_of(Quat(-0.0, -0.0, 0.0, 1.0));
  CHECK(y == Approx(M_PI));
  CHECK(y > -M_PI);
  CHECK(make_pose(Vec3::Zero(), quat_from_yaw(-M_PI)).yaw == Approx(M_PI));
}

TEST_CASE("Y-up positions map (x, y, z)_Y -> (x, -z, y)_Z", "[geometry]") {
  const Pose p = pose_from_mocap(Vec3(1.0, 2.0, 3.0), Quat::Identity(), UpAxis::Y);
  CHECK(p.position.x() == Approx(1.0));
  CHECK(p.position.y() == Approx(-3.0));
  CHECK(p.position.z() == Approx(2.0));
  // Identity in Y-up is identity in Z-up.
  CHECK(p.orientation.angularDistance(Quat::Identity()) < 1e-12);
  CHECK(p.yaw == Approx(0.0).margin(1e-12));
  // Z-up input passes through.
  const Pose z = pose_from_mocap(Vec3(1.0, 2.0, 3.0), quat_from_yaw(0.3), UpAxis::Z);
  CHECK(z.position.isApprox(Vec3(1.0, 2.0, 3.0)));
  CHECK(z.yaw == Approx(0.3));
}

TEST_CASE("a Y-up body yawed by theta about +y_Y has yaw theta (CCW seen from above)",
          "[geometry]") {
  for (double theta : {0.1, 0.5, 1.0, 1.5, 2.5, 3.0, -0.4, -1.7, -3.0}) {
    const Quat q_y(Eigen::AngleAxisd(theta, Vec3::UnitY()));
    const Pose p = pose_from_mocap(Vec3::Zero(), q_y, UpAxis::Y);
    CHECK(angle_diff(p.yaw, theta) < 1e-9);
    // The body's forward axis (x) seen in Z-up turns CCW by theta.
    const Vec3 fwd = p.orientation * Vec3::UnitX();
    CHECK(fwd.x() == Approx(std::cos(theta)).margin(1e-9));
    CHECK(fwd.y() == Approx(std::sin(theta)).margin(1e-9));
    CHECK(fwd.z() == Approx(0.0).margin(1e-9));
  }
  // Cross-check the physical picture: in Y-up (x forward, y up, z right) a positive turn
  // about +y takes +x towards -z_Y, which is +y_Z (left): a CCW turn.
  const Quat q90(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitY()));
  const Vec3 fwd_y = q90 * Vec3::UnitX();
  CHECK(fwd_y.z() == Approx(-1.0));
  const Pose p = pose_from_mocap(fwd_y, Quat::Identity(), UpAxis::Y);
  CHECK(p.position.y() == Approx(1.0));
}

TEST_CASE("pose_to_mocap inverts pose_from_mocap for random poses", "[geometry]") {
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (UpAxis up : {UpAxis::Y, UpAxis::Z}) {
    for (int i = 0; i < 300; ++i) {
      const Vec3 pos(u(rng), u(rng), u(rng));
      const Quat q = Quat(u(rng), u(rng), u(rng), u(rng)).normalized();
      const Pose p = pose_from_mocap(pos, q, up);
      Vec3 pos2;
      Quat q2;
      pose_to_mocap(p, up, pos2, q2);
      CHECK((pos2 - pos).norm() < 1e-12);
      CHECK(q2.angularDistance(q) < 1e-9);
      // And the other way round, from a Skein pose.
      const Pose s = make_pose(pos, q);
      pose_to_mocap(s, up, pos2, q2);
      const Pose back = pose_from_mocap(pos2, q2, up);
      CHECK((back.position - s.position).norm() < 1e-12);
      CHECK(angle_diff(back.yaw, s.yaw) < 1e-9);
    }
  }
}

TEST_CASE("make_pose normalises the orientation", "[geometry]") {
  const Pose p = make_pose(Vec3::Zero(), Quat(2.0, 0.0, 0.0, 2.0));
  CHECK(p.orientation.norm() == Approx(1.0));
  CHECK(p.yaw == Approx(M_PI / 2));
}

TEST_CASE("wrap_angle maps into -pi exclusive to pi inclusive and keeps the angle", "[geometry]") {
  CHECK(wrap_angle(0.0) == 0.0);
  CHECK(wrap_angle(M_PI) == Approx(M_PI));
  CHECK(wrap_angle(-M_PI) == Approx(M_PI));
  CHECK(wrap_angle(3 * M_PI) == Approx(M_PI));
  CHECK(wrap_angle(-3 * M_PI) == Approx(M_PI));
  CHECK(wrap_angle(2 * M_PI) == Approx(0.0).margin(1e-12));
  CHECK(wrap_angle(-2 * M_PI) == Approx(0.0).margin(1e-12));
  CHECK(wrap_angle(M_PI + 0.1) == Approx(-M_PI + 0.1));
  CHECK(wrap_angle(-M_PI - 0.1) == Approx(M_PI - 0.1));
  CHECK(wrap_angle(1e-300) == 1e-300);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1e4, 1e4);
  for (int i = 0; i < 2000; ++i) {
    const double a = u(rng);
    const double w = wrap_angle(a);
    CHECK(w > -M_PI);
    CHECK(w <= M_PI);
    const double turns = (a - w) / (2 * M_PI);
    CHECK(std::abs(turns - std::round(turns)) < 1e-9);
  }
}
