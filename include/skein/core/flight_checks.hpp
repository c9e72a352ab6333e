// The in-flight identity checks: a drone's mocap body against the drone's own telemetry.
//
// Two checks, both pure (time injected, fixed storage, no clock, socket or log):
// - at takeoff (core::Supervisor, staggered takeoff): the drones take off one at a time and the
//   body that rose must be the one bound to the drone just launched (FlightCheckParams);
// - in flight (TelemetryCheck below): mocap height above where the body sat against the Tello's
//   tof, mocap velocity in the body frame against vgx/vgy, mocap yaw rate against the rate of the
//   Tello's own yaw. A disagreement that lasts telemetry_window_s is a mismatch (a body swap in
//   the mocap software, a body that jumped to another marker set).
// Every member function is control-loop safe (no allocation, lock, log or block).
#pragma once

#include <cstddef>
#include <cstdint>

#include "skein/core/geometry.hpp"

namespace skein::core {

/// The thresholds (config `flight_checks:`; the defaults' reasoning is in config/sim.yaml).
struct FlightCheckParams {
  bool staggered_takeoff = true;        // one drone at a time, each checked; false: all at once
  double takeoff_rise_m = 0.3;          // a body "rose": this far above where it sat at start
  double identity_timeout_s = 4.0;      // launched, telemetry airborne, and no body rose by then
  bool telemetry_check = true;          // the in-flight comparison
  double telemetry_window_s = 1.0;      // a disagreement must last this long
  double telemetry_max_age_s = 0.5;     // older telemetry is not compared
  double height_tolerance_m = 0.3;      // |mocap height - tof| (both above where the drone sat)
  double velocity_tolerance_mps = 0.5;  // |mocap body-frame xy velocity - vgx/vgy * vg_unit|
  double vg_unit_mps = 0.1;             // one vgx/vgy count in m/s (undocumented: dm/s)
  double yaw_rate_tolerance_rad_s = 0.5;
  double yaw_rate_baseline_s = 0.5;  // both yaw rates over this long (the Tello's yaw is whole deg)
};

/// The Tello's own state (its latest state datagram), as the checks need it.
struct TelloState {
  bool has = false;               // at least one state datagram
  double time_s = 0;              // when it arrived (the supervisor's clock)
  int tof_cm = 0;                 // time-of-flight height above the floor
  int h_cm = 0;                   // height since takeoff
  int vgx = 0, vgy = 0, vgz = 0;  // body frame x forward, y right, z down; unit vg_unit_mps
  int yaw_deg = 0;                // clockwise positive (Skein's yaw is counter-clockwise)
};

enum class CheckQuantity : std::uint8_t { none, height, velocity, yaw_rate };
const char* to_string(CheckQuantity q) noexcept;

/// What disagreed, and the two values (m, m/s or rad/s).
struct Mismatch {
  CheckQuantity quantity = CheckQuantity::none;
  double mocap = 0.0, telemetry = 0.0;
  double mocap2 = 0.0, telemetry2 = 0.0;  // velocity: the body-frame y (right) components
};

/// One drone's in-flight comparison. Control-loop safe.
class TelemetryCheck {
 public:
  /// At the start of a flight: where the body sat on the floor.
  void reset(double ground_z) noexcept;
  /// Not compared this tick (not airborne, stale inputs): every window starts again.
  void pause() noexcept;
  /// One tick. `velocity` is the mocap world velocity, `yaw` the mocap yaw (CCW, rad). True
  /// once a disagreement has lasted telemetry_window_s; `out` says which and by how much.
  bool step(const FlightCheckParams& p, const TelloState& tel, const Vec3& position,
            const Vec3& velocity, double yaw, double t, Mismatch& out) noexcept;

 private:
  bool over(CheckQuantity q, bool bad, double t, double window) noexcept;

  double ground_z_ = 0.0;
  double since_[4] = {-1, -1, -1, -1};  // per CheckQuantity: disagreeing since (-1: agrees)
  bool have_ref_ = false;               // the yaw-rate baseline's start
  double ref_t_ = 0.0, ref_tel_yaw_ = 0.0, ref_mocap_yaw_ = 0.0, ref_mocap_t_ = 0.0;
  double last_tel_t_ = -1.0;
  double tel_rate_ = 0.0, mocap_rate_ = 0.0;
  bool have_rate_ = false;
};

}  // namespace skein::core
