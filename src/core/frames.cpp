#include "skein/core/frames.hpp"

#include <cmath>

namespace skein::core {

Vec2 world_to_body(const Vec2& v, double yaw) noexcept {
  const double c = std::cos(yaw), s = std::sin(yaw);
  return Vec2(c * v.x() + s * v.y(), -s * v.x() + c * v.y());  // eq. 7/8
}

Vec2 body_to_world(const Vec2& v, double yaw) noexcept {
  const double c = std::cos(yaw), s = std::sin(yaw);
  return Vec2(c * v.x() - s * v.y(), s * v.x() + c * v.y());  // eq. 1 (planar part)
}

Vec3 world_to_body(const Vec3& v, double yaw) noexcept {
  const Vec2 xy = world_to_body(Vec2(v.x(), v.y()), yaw);
  return Vec3(xy.x(), xy.y(), v.z());
}

Vec3 body_to_world(const Vec3& v, double yaw) noexcept {
  const Vec2 xy = body_to_world(Vec2(v.x(), v.y()), yaw);
  return Vec3(xy.x(), xy.y(), v.z());
}

Eigen::Matrix3d world_to_body_transform(const Vec2& p, double yaw) noexcept {
  const double c = std::cos(yaw), s = std::sin(yaw);
  Eigen::Matrix3d t;
  t << c, s, -p.x() * c - p.y() * s,  // eq. 9, row 1
      -s, c, p.x() * s - p.y() * c,   // eq. 9, row 2
      0.0, 0.0, 1.0;
  return t;
}

Vec2 body_frame_error(const Vec2& desired, const Vec2& actual, double yaw) noexcept {
  const Eigen::Vector3d e = world_to_body_transform(actual, yaw) * desired.homogeneous();
  return Vec2(e.x(), e.y());
}

Vec3 to_leader_frame(const Pose& leader, const Vec3& world) noexcept {
  return world_to_body(Vec3(world - leader.position), leader.yaw);
}

Vec3 from_leader_frame(const Pose& leader, const Vec3& local) noexcept {
  return leader.position + body_to_world(local, leader.yaw);
}

}  // namespace skein::core
