// The formation control law: from the leader's pose, a follower's pose and its slot to Tello rc
// values, through the PIDs of eq. 10-12 (core/pid.hpp) on the body-frame error of eq. 9.
//
// Follower (follow()):
//   desired position  p_d = p_L + R(psi_L) l^d   (l^d = slot lx, ly; the inverse of eq. 2)
//   desired altitude  z_d = z_L + slot.dz;  desired yaw psi_d = psi_L + slot.dyaw
//   body error        e_b = eq. 9 (R(psi_F)^T (p_d - p_F)), e_z = z_d - z_F, e_yaw = wrap(psi_d -
//   psi_F) formation error   eq. 5 in the leader frame: l^d - l (l from eq. 2) u_x, u_y =
//   PID_xy(e_bx), PID_xy(e_by);  u_z = PID_z(e_z);  u_yaw = PID_yaw(e_yaw)
// Tello rc mapping (a right+, b forward+, c up+, d clockwise+; Skein's body y is LEFT and yaw
// is counter-clockwise): a = -u_y, b = u_x, c = u_z, d = -u_yaw, each rounded and saturated to
// -100..100.
// Optional feed-forward (LawGains::leader_feedforward; off = the paper's law as written): the
// slot's motion through the inverse of the drone's model (core/axis_model.hpp), per axis in the
// follower's body frame,
//     u_ff = (v_ref + tau a_ref) / k        (the FOPDT model v' = (k u - v)/tau solved for u)
// with v_ref, a_ref the world velocity and acceleration of the slot point,
// v_L + w_L x R(psi_L) l^d + R(psi_L) dl^d/dt and a_L - w_L^2 R(psi_L) l^d (w_L = 0: the
// leader's own motion; dl^d/dt: a slot moving along a switch's path),
// rotated into the body frame; on yaw u_ff = w_L / k_yaw. Added before saturation.
//
// track_point(): the same PID path towards a world target (the leader tracking its reference
// trajectory, hover, hold), with the target's velocity/yaw rate as feed-forward when enabled.
#pragma once

#include "skein/core/axis_model.hpp"
#include "skein/core/formation.hpp"
#include "skein/core/geometry.hpp"
#include "skein/core/pid.hpp"
#include "skein/core/rc.hpp"

namespace skein::core {

struct LawGains {
  PidGains xy;   // body x and y (u in rc units per metre of eq. 9 error)
  PidGains z;    // altitude
  PidGains yaw;  // yaw (rc units per rad)
  bool leader_feedforward = false;
  DroneModel model;  // the feed-forward's inverse model (nominal: a slow-mode Tello)
};

/// PID state per axis; reset it (LawState{}) when a drone starts being controlled.
struct LawState {
  PidState x, y, z, yaw;
};

// Rc (the Tello rc channels, each in -100..100): core/rc.hpp.

/// Optional motion of the leader (world frame), for feed-forward.
struct LeaderMotion {
  Vec3 velocity = Vec3::Zero();
  Vec3 acceleration = Vec3::Zero();
  Vec3 slot_velocity = Vec3::Zero();  // the slot's own motion (a switch): d/dt (lx, ly, dz)
  double yaw_rate = 0.0;              // rad/s, counter-clockwise
};

/// A world target for track_point().
struct Target {
  Vec3 position = Vec3::Zero();
  double yaw = 0.0;
  Vec3 velocity = Vec3::Zero();      // feed-forward only
  Vec3 acceleration = Vec3::Zero();  // feed-forward only
  double yaw_rate = 0.0;             // feed-forward only
};

struct LawOutput {
  Vec3 desired_position = Vec3::Zero();  // world
  double desired_yaw = 0.0;              // world, wrapped
  Vec3 body_error = Vec3::Zero();        // eq. 9 x/y in the controlled drone's body frame; z
  double yaw_error = 0.0;                // wrap(desired_yaw - yaw)
  Vec2 formation_error = Vec2::Zero();   // eq. 5 in the leader frame (follow() only)
  Rc rc;
};

/// Rounds and saturates a command to an rc value in -100..100; non-finite gives 0.
/// Control-loop safe.
int to_rc(double u) noexcept;

/// The follower law (see the header comment). `leader_motion` may be null (no feed-forward).
/// Non-finite poses or dt give rc 0 0 0 0 and leave the PID states unchanged.
/// Control-loop safe.
LawOutput follow(const Pose& leader, const LeaderMotion* leader_motion, const Pose& follower,
                 const Slot& slot, const LawGains& gains, LawState& state, double dt) noexcept;

/// The point-tracking law (leader on its trajectory, hover, hold). Feed-forward of the target's
/// velocity and yaw rate when gains.leader_feedforward is on. Control-loop safe.
LawOutput track_point(const Target& target, const Pose& self, const LawGains& gains,
                      LawState& state, double dt) noexcept;

}  // namespace skein::core
