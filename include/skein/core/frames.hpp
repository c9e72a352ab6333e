// World <-> body frame transforms of the paper's eq. 7-9 (planar, about +z).
// Pure; every function is cheap, allocation-free and control-loop safe.
//
//   eq. 7/8:  [x'; y'] = [cos psi, sin psi; -sin psi, cos psi] [x_w; y_w]   (world -> body)
//   eq. 9:    [e_x; e_y; 1] = T(psi, x_w, y_w) [x_dw; y_dw; 1], with
//             T = [ cos psi,  sin psi, -x_w cos psi - y_w sin psi;
//                  -sin psi,  cos psi,  x_w sin psi - y_w cos psi;
//                   0,        0,        1 ]
//             i.e. the desired position expressed in the body frame of a vehicle at (x_w, y_w)
//             with yaw psi; equal to eq. 7 minus eq. 8.
// psi is the yaw of the vehicle whose body frame is meant (counter-clockwise, Skein's Z-up world).
#pragma once

#include <Eigen/Core>

#include "skein/core/geometry.hpp"

namespace skein::core {

/// eq. 7/8: a world-frame planar vector expressed in a body frame with yaw `yaw`.
/// Control-loop safe.
Vec2 world_to_body(const Vec2& v_world, double yaw) noexcept;

/// The inverse of world_to_body: a body-frame planar vector in the world frame (eq. 1's
/// rotation). Control-loop safe.
Vec2 body_to_world(const Vec2& v_body, double yaw) noexcept;

/// 3-D variants: x/y rotated as above, z passed through unchanged. Control-loop safe.
Vec3 world_to_body(const Vec3& v_world, double yaw) noexcept;
Vec3 body_to_world(const Vec3& v_body, double yaw) noexcept;

/// eq. 9's homogeneous transform T for a vehicle at world position `position` with yaw `yaw`:
/// maps homogeneous world points to homogeneous body points. Control-loop safe.
Eigen::Matrix3d world_to_body_transform(const Vec2& position, double yaw) noexcept;

/// eq. 9: the error from `actual` to `desired` (both world) in the body frame of the vehicle
/// at `actual` with yaw `yaw`. Control-loop safe.
Vec2 body_frame_error(const Vec2& desired, const Vec2& actual, double yaw) noexcept;

/// A world point in the leader frame as (l_x, l_y, dz): eq. 2 plus the height above the
/// leader; what assignment and transition planning take as a follower's current "slot".
/// Control-loop safe.
Vec3 to_leader_frame(const Pose& leader, const Vec3& world) noexcept;

/// The inverse: the world point of a leader-frame (l_x, l_y, dz). Control-loop safe.
Vec3 from_leader_frame(const Pose& leader, const Vec3& local) noexcept;

}  // namespace skein::core
