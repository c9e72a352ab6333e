// The simulated lab's physics: every drone's body as a point mass with a yaw, driven by Tello rc
// sticks through a first-order velocity response, plus takeoff/land profiles, emergency free
// fall, scripted moves, wind gusts and a crude downwash penalty. Pure: no sockets, clocks or
// logging; `dt` and `now` are injected. step() never allocates (fixed capacity per drone).
//
// Each body may have its own Dynamics (sim/spread.hpp draws them). The horizontal response is
//   a_xy = (v_des - v_xy) / tau_xy                                  (forward and lateral alike)
// or, when a body's lateral gain or tau differs from its forward one, per body axis:
//   a_f = (k_f rc_b/100 - v.f) / tau_f,  a_r = (k_r rc_a/100 - v.r) / tau_r,  a_xy = a_f f + a_r r
// and in both cases |a_xy| <= max_acc_xy. z and yaw: v' = (k rc/100 - v) / tau per axis.
//
// Frames: Skein's world is Z-up, yaw counter-clockwise positive. rc axes are body-frame sticks:
// a = right(+), b = forward(+), c = up(+), d = clockwise(+) seen from above, so
// body forward = (cos psi, sin psi), body right = (sin psi, -cos psi), and d>0 makes psi fall.
#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include "skein/core/geometry.hpp"
#include "skein/core/neighbour_grid.hpp"

namespace skein::sim {

/// Dynamics parameters. Defaults model a Tello in slow mode (see README "skein-sim"): the SDK does
/// not document the rc scale; tello_gazebo's 8 m/s is fast mode, so we take 1.5 m/s xy, 1.0 m/s z
/// and drone_arena's calibrated 1.55 rad/s yaw at full stick, tau 0.4 s, 100 ms transport delay.
struct Dynamics {
  double full_stick_xy_mps = 1.5;       // horizontal speed at |rc| = 100 (forward; lateral too ...)
  double full_stick_lateral_mps = 0.0;  // ... unless this is > 0: body-lateral speed (rc a)
  double full_stick_z_mps = 1.0;        // vertical speed at |rc| = 100
  double full_stick_yaw_rps = 1.55;     // yaw rate at |rc| = 100 (rad/s)
  double tau_xy_s = 0.4;                // first-order time constants: v' = (k rc/100 - v)/tau
  double tau_lateral_s = 0.0;           // body-lateral tau when > 0 (else tau_xy_s)
  double tau_z_s = 0.4;
  double tau_yaw_s = 0.15;
  double max_acc_xy = 2.5;        // m/s^2 (norm of the horizontal acceleration)
  double max_acc_z = 2.0;         // m/s^2
  double delay_s = 0.1;           // rc transport delay (Wi-Fi + onboard): takes effect after it
  double takeoff_alt_m = 0.8;     // takeoff climbs to this height
  double takeoff_spinup_s = 1.0;  // motors spin before the climb
  double takeoff_climb_mps = 0.5;
  double land_mps = 0.5;           // descent speed while landing
  double downwash_radius_m = 0.3;  // a drone below another within this horizontal distance ...
  double downwash_height_m = 1.0;  // ... and this vertical distance ...
  double downwash_acc = 1.5;       // ... is pushed down by up to this acceleration (m/s^2)
  double gravity = 9.81;
};

/// The body-lateral full-stick speed and tau in effect (the forward ones unless set > 0).
/// Control-loop safe.
inline double lateral_full_stick_mps(const Dynamics& d) noexcept {
  return d.full_stick_lateral_mps > 0.0 ? d.full_stick_lateral_mps : d.full_stick_xy_mps;
}
inline double lateral_tau_s(const Dynamics& d) noexcept {
  return d.tau_lateral_s > 0.0 ? d.tau_lateral_s : d.tau_xy_s;
}

/// What the motors are doing. Landed drones do not move.
enum class Motor { landed, taking_off, flying, moving, landing, falling };

/// Name of a motor state for CSVs and logs ("landed", "flying", ...).
const char* motor_name(Motor m) noexcept;

/// A latched rc stick command.
struct Rc {
  int a = 0, b = 0, c = 0, d = 0;
};

/// One drone's body. Plain data; the World owns an array of these.
struct Body {
  core::Vec3 pos = core::Vec3::Zero();  // m, world
  core::Vec3 vel = core::Vec3::Zero();  // m/s, world
  core::Vec3 acc = core::Vec3::Zero();  // m/s^2, world, last step (for tilt and agx/y/z)
  double yaw = 0.0;                     // rad, CCW
  double yaw_rate = 0.0;                // rad/s, CCW
  Motor motor = Motor::landed;
  double phase_t = 0.0;  // time spent in the current takeoff/land phase
  Rc rc;                 // rc in effect (after the transport delay)
  // Rc transport delay: a fixed ring of (apply time, rc); when full the oldest applies at once.
  static constexpr std::size_t kDelaySlots = 64;
  std::array<double, kDelaySlots> rc_due{};
  std::array<Rc, kDelaySlots> rc_queue{};
  std::size_t rc_head = 0, rc_count = 0;
  // Scripted move (`up x`, `cw x`, `go x y z s`): straight line at `move_speed`, then yaw turn.
  core::Vec3 move_target = core::Vec3::Zero();
  double move_yaw_target = 0.0;  // absolute yaw to reach, unwrapped
  double move_yaw_left = 0.0;    // signed yaw still to turn (rad)
  double move_speed = 1.0;       // m/s
  // Wind gust: an acceleration (m/s^2, world) applied until gust_until.
  core::Vec3 gust = core::Vec3::Zero();
  double gust_until = -1.0;
  double motor_time_s = 0.0;  // seconds the motors have run (state `time:`)
  double ground_z = 0.0;      // where a landed body rests (World::place; the floor otherwise)
};

class World {
 public:
  /// `n` drones on the ground at `start` positions (size n; missing ones at the origin).
  /// `per_body`: each body's own dynamics (size n), or empty: every body flies `dyn`.
  /// Throws std::invalid_argument if per_body is neither empty nor of size n.
  /// Not control-loop safe (allocates).
  World(std::size_t n, const Dynamics& dyn, const std::vector<core::Vec3>& start = {},
        std::vector<Dynamics> per_body = {});

  std::size_t size() const noexcept { return bodies_.size(); }
  const Body& body(std::size_t i) const { return bodies_.at(i); }
  Body& body(std::size_t i) { return bodies_.at(i); }
  /// The shared dynamics (gravity, takeoff, downwash; every body's when there is no per_body).
  const Dynamics& dynamics() const noexcept { return dyn_; }
  Dynamics& dynamics() noexcept { return dyn_; }
  /// Body i's dynamics: its own if the world has per-body dynamics, else dynamics().
  /// Control-loop safe.
  const Dynamics& dynamics(std::size_t i) const noexcept {
    return per_body_.empty() ? dyn_ : per_body_[i];
  }

  /// Latches an rc command received at `now`; it takes effect at now + delay. Values are clamped
  /// to -100..100. No allocation.
  void set_rc(std::size_t i, const Rc& rc, double now) noexcept;
  /// Starts a takeoff (landed -> taking_off). Returns false if not landed.
  bool takeoff(std::size_t i) noexcept;
  /// Starts a landing from any airborne state. Returns false if not airborne.
  bool land(std::size_t i) noexcept;
  /// Motors stop at once; an airborne drone falls freely to the ground.
  void emergency(std::size_t i) noexcept;
  /// Hover: cancels a move, zeroes the latched and queued rc.
  void stop(std::size_t i) noexcept;
  /// Starts a move: `delta_body` (m) in the body frame (x forward, y right, z up), then a yaw turn
  /// of `turn_cw` rad (clockwise positive), at `speed` m/s. Only from flying. Returns false
  /// otherwise.
  bool move(std::size_t i, const core::Vec3& delta_body, double turn_cw, double speed) noexcept;
  /// A wind gust: acceleration `acc` (world, m/s^2) for `duration` s from `now`.
  void gust(std::size_t i, const core::Vec3& acc, double duration, double now) noexcept;
  /// Puts a LANDED drone at `pos` (world, m; z above 0: resting on something, e.g. a table)
  /// with yaw `yaw` (rad). Returns false (nothing changed) if it is not landed. A takeoff from
  /// there climbs to takeoff_alt_m above it; landing or falling ends on the floor (z 0).
  bool place(std::size_t i, const core::Vec3& pos, double yaw) noexcept;
  /// Puts a drone back on the ground at its current xy, motors off, everything zeroed.
  void reset_landed(std::size_t i) noexcept;

  /// Advances every drone by `dt` to time `now` (= previous now + dt). No allocation.
  void step(double dt, double now) noexcept;

  /// Orientation for mocap and state: yaw plus the small-angle tilt that produces the current
  /// horizontal acceleration (pitch nose-down to accelerate forward, roll right to go right).
  core::Quat orientation(std::size_t i) const noexcept;
  /// Tilt in the body frame (rad): pitch (nose up +), roll (right wing down +), from acceleration.
  void tilt(std::size_t i, double& pitch, double& roll) const noexcept;

 private:
  void step_body(std::size_t i, double dt, double now) noexcept;
  double downwash(std::size_t i) const noexcept;

  Dynamics dyn_;
  std::vector<Dynamics> per_body_;  // empty: every body flies dyn_
  std::vector<Body> bodies_;
  core::NeighbourGrid near_;  // step(): who may be above whom (downwash), O(n) not O(n^2)
};

}  // namespace skein::sim
