#include "skein/core/geometry.hpp"

#include <algorithm>
#include <cmath>

namespace skein::core {
namespace {
// +90 deg about x: maps Y-up world vectors into the Z-up world.
const Quat& y_up_to_z_up() {
  static const Quat q(Eigen::AngleAxisd(M_PI / 2.0, Vec3::UnitX()));
  return q;
}
}  // namespace

double wrap_angle(double a) noexcept {
  if (a > -M_PI && a <= M_PI) return a;  // already in range: exact (fmod below rounds)
  a = std::fmod(a + M_PI, 2.0 * M_PI);
  if (a <= 0.0) a += 2.0 * M_PI;
  return a - M_PI;
}

double yaw_of(const Quat& q) noexcept {
  // wrap_angle: atan2 gives -pi for a -0.0 numerator; Pose::yaw promises (-pi, pi].
  return wrap_angle(std::atan2(2.0 * (q.w() * q.z() + q.x() * q.y()),
                               1.0 - 2.0 * (q.y() * q.y() + q.z() * q.z())));
}

Pose make_pose(const Vec3& position, const Quat& orientation) noexcept {
  Pose p;
  p.position = position;
  p.orientation = orientation.normalized();
  p.yaw = yaw_of(p.orientation);
  return p;
}

Pose pose_from_mocap(const Vec3& position, const Quat& orientation, UpAxis up) noexcept {
  if (up == UpAxis::Z) return make_pose(position, orientation);
  const Quat& r = y_up_to_z_up();
  return make_pose(r * position, r * orientation.normalized() * r.conjugate());
}

void pose_to_mocap(const Pose& pose, UpAxis up, Vec3& position, Quat& orientation) noexcept {
  if (up == UpAxis::Z) {
    position = pose.position;
    orientation = pose.orientation;
    return;
  }
  const Quat& r = y_up_to_z_up();
  position = r.conjugate() * pose.position;
  orientation = r.conjugate() * pose.orientation * r;
}

double tilt_of(const Quat& q) noexcept {
  const double c = 1.0 - 2.0 * (q.x() * q.x() + q.y() * q.y());
  return std::acos(std::clamp(c, -1.0, 1.0));
}

Quat quat_from_yaw(double yaw) noexcept {
  return Quat(Eigen::AngleAxisd(yaw, Vec3::UnitZ()));
}

}  // namespace skein::core
