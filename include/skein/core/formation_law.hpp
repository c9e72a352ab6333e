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
// Optional feed-forward (LawGains::leader_feedforward; off by default = the paper's law as
// written): the world velocity of the slot point, v_L + w_L x R(psi_L) l^d (with w_L = 0 simply
// the leader's velocity), rotated into the follower body frame, times ff_rc_per_mps, plus
// -ff_rc_per_radps * w_L on d, is added before saturation.
//
// track_point(): the same PID path towards a world target (the leader tracking its reference
// trajectory, hover, hold), with the target's velocity/yaw rate as feed-forward when enabled.
#pragma once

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
  double ff_rc_per_mps = 50.0;    // rc per m/s (a slow-mode Tello: ~2 m/s at full stick)
  double ff_rc_per_radps = 64.0;  // rc per rad/s (~1.55 rad/s at full stick)
};

/// PID state per axis; reset it (LawState{}) when a drone starts being controlled.
struct LawState {
  PidState x, y, z, yaw;
};

// Rc (the Tello rc channels, each in -100..100): core/rc.hpp.

/// Optional motion of the leader (world frame), for feed-forward.
struct LeaderMotion {
  Vec3 velocity = Vec3::Zero();
  double yaw_rate = 0.0;  // rad/s, counter-clockwise
};

/// A world target for track_point().
struct Target {
  Vec3 position = Vec3::Zero();
  double yaw = 0.0;
  Vec3 velocity = Vec3::Zero();  // feed-forward only
  double yaw_rate = 0.0;         // feed-forward only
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
