// The in-flight comparison of mocap against the Tello's telemetry (see flight_checks.hpp).
#include "skein/core/flight_checks.hpp"

#include <cmath>
#include <numbers>

#include "skein/core/frames.hpp"

namespace skein::core {

const char* to_string(CheckQuantity q) noexcept {
  switch (q) {
    case CheckQuantity::none:
      return "none";
    case CheckQuantity::height:
      return "height";
    case CheckQuantity::velocity:
      return "velocity";
    case CheckQuantity::yaw_rate:
      return "yaw_rate";
  }
  return "?";
}

void TelemetryCheck::reset(double ground_z) noexcept {
  *this = TelemetryCheck{};
  ground_z_ = ground_z;
}

void TelemetryCheck::pause() noexcept {
  for (double& s : since_) s = -1.0;
  have_ref_ = false;
  have_rate_ = false;
}

bool TelemetryCheck::over(CheckQuantity q, bool bad, double t, double window) noexcept {
  double& since = since_[static_cast<std::size_t>(q)];
  if (!bad) {
    since = -1.0;
    return false;
  }
  if (since < 0.0) since = t;
  return t - since >= window;
}

bool TelemetryCheck::step(const FlightCheckParams& p, const TelloState& tel, const Vec3& position,
                          const Vec3& velocity, double yaw, double t, Mismatch& out) noexcept {
  if (!tel.has || t - tel.time_s > p.telemetry_max_age_s) {
    pause();
    return false;
  }
  const double w = p.telemetry_window_s;
  // Height: both above the floor. The body sat on the floor at start (ground_z_); the tof reads
  // the distance to the floor below it (a real Tello's never reads below ~10 cm: on the ground
  // its reading is the floor of the sensor, so it is not subtracted).
  const double mocap_h = position.z() - ground_z_;
  const double tof_h = tel.tof_cm * 0.01;
  if (over(CheckQuantity::height, std::abs(mocap_h - tof_h) > p.height_tolerance_m, t, w)) {
    out = Mismatch{CheckQuantity::height, mocap_h, tof_h, 0.0, 0.0};
    return true;
  }
  // Velocity in the Tello's body frame: x forward, y right (world_to_body's y is left).
  const Vec3 b = world_to_body(velocity, yaw);
  const double fwd = b.x(), right = -b.y();
  const double vx = tel.vgx * p.vg_unit_mps, vy = tel.vgy * p.vg_unit_mps;
  const double dv = std::hypot(fwd - vx, right - vy);
  if (over(CheckQuantity::velocity, dv > p.velocity_tolerance_mps, t, w)) {
    out = Mismatch{CheckQuantity::velocity, fwd, vx, right, vy};
    return true;
  }
  // Yaw rate over a baseline of yaw_rate_baseline_s of the Tello's own samples (its yaw is whole
  // degrees at ~10 Hz: one sample's difference is 10 deg/s of quantisation).
  const double tel_yaw = -tel.yaw_deg * (std::numbers::pi / 180.0);  // clockwise deg -> CCW rad
  if (tel.time_s != last_tel_t_) {
    last_tel_t_ = tel.time_s;
    if (!have_ref_) {
      have_ref_ = true;
      ref_t_ = tel.time_s;
      ref_tel_yaw_ = tel_yaw;
      ref_mocap_yaw_ = yaw;
      ref_mocap_t_ = t;
    } else if (tel.time_s - ref_t_ >= p.yaw_rate_baseline_s && t > ref_mocap_t_) {
      tel_rate_ = wrap_angle(tel_yaw - ref_tel_yaw_) / (tel.time_s - ref_t_);
      mocap_rate_ = wrap_angle(yaw - ref_mocap_yaw_) / (t - ref_mocap_t_);
      have_rate_ = true;
      ref_t_ = tel.time_s;
      ref_tel_yaw_ = tel_yaw;
      ref_mocap_yaw_ = yaw;
      ref_mocap_t_ = t;
    }
  }
  const bool yaw_bad = have_rate_ && std::abs(tel_rate_ - mocap_rate_) > p.yaw_rate_tolerance_rad_s;
  if (over(CheckQuantity::yaw_rate, yaw_bad, t, w)) {
    out = Mismatch{CheckQuantity::yaw_rate, mocap_rate_, tel_rate_, 0.0, 0.0};
    return true;
  }
  return false;
}

}  // namespace skein::core
