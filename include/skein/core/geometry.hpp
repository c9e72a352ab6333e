// Geometry shared by every part: the pose type, yaw extraction, mocap world conventions.
// Pure: no threads, sockets, clocks or logging. All calls are cheap and control-loop safe.
#pragma once

#include <Eigen/Geometry>

namespace skein::core {

using Vec3 = Eigen::Vector3d;
using Vec2 = Eigen::Vector2d;
using Quat = Eigen::Quaterniond;

/// The up axis of a motion-capture world. Skein's own world is always Z-up, right-handed
/// (x forward, y left, z up); a Y-up mocap world (OptiTrack's default) is converted on input.
enum class UpAxis { Z, Y };

/// A rigid-body pose in Skein's Z-up world. `yaw` is the rotation about +z (rad, (-pi, pi]),
/// counter-clockwise seen from above, derived from `orientation` by make_pose().
struct Pose {
  Vec3 position = Vec3::Zero();
  Quat orientation = Quat::Identity();
  double yaw = 0.0;
};

/// Wraps an angle to (-pi, pi]. Control-loop safe.
double wrap_angle(double a) noexcept;

/// Yaw (rotation about +z) of a Z-up orientation. Control-loop safe.
double yaw_of(const Quat& q) noexcept;

/// A pose from a Z-up position and orientation (yaw computed). Control-loop safe.
Pose make_pose(const Vec3& position, const Quat& orientation) noexcept;

/// A pose from raw mocap values in the given world convention. Y-up input (x, y=up, z) is
/// rotated +90 deg about x into Z-up: (x, y, z)_Y -> (x, -z, y)_Z, and the orientation is
/// conjugated by the same rotation so a body at identity in Y-up is at identity in Z-up.
Pose pose_from_mocap(const Vec3& position, const Quat& orientation, UpAxis up) noexcept;

/// The inverse of pose_from_mocap's conversion (used by the simulated mocap to emit Y-up).
void pose_to_mocap(const Pose& pose, UpAxis up, Vec3& position, Quat& orientation) noexcept;

/// The tilt of a unit quaternion: the angle between its body z axis and the world's +z (rad,
/// [0, pi]). Control-loop safe.
double tilt_of(const Quat& q) noexcept;

/// A Z-up orientation with the given yaw and zero roll/pitch.
Quat quat_from_yaw(double yaw) noexcept;

}  // namespace skein::core
