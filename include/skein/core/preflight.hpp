// Preflight: the lab checked before every takeoff (`skeinctl preflight`, and inside every
// `start`, which is refused while any check fails). Pure: the caller (daemon::FlightStack::
// preflight) gathers one PreflightDrone per drone from the Tello link, the mocap binding, the
// latest mocap sample and the mocap source's figures, and this turns them into a list of checks,
// each with a name, the drone it is about ("" = the whole fleet), a verdict, the measured value
// and one line saying what to do. No threads, sockets, clocks or logging (every age comes in).
// Allocates (strings): never call it from the control loop.
//
// The checks, per drone unless said otherwise:
//   link, sdk_mode    the Tello link is up and the drone accepted `command`
//   state_stream      its state datagrams arrive at >= min_state_hz and the last is recent
//   battery           >= safety.battery_floor_pct + battery_margin_pct
//   tello_on_ground   the Tello's own h (0) and tof (<= airborne_tof_cm) say it is down
//   identity          nobody reported a problem with who this drone is (serial mismatch, ...)
//   body_bound        its mocap body is bound (by name or id)
//   body_fresh        its latest sample is tracking-valid and at most max_body_age_s old
//   mocap_rate        its body's rate >= mocap_min_rate_ratio x mocap.rate_hz
//   mocap_latency     its body's mean latency <= mocap_max_latency_ms
//   on_floor          the body's z within floor_tolerance_m of the floor (geofence_min.z)
//   level             the body's tilt <= max_tilt
//   in_geofence       the body's x, y inside the geofence (z: on_floor's job), z <= max z
//   separation        its nearest neighbour's body >= safety.min_separation_m away
//   up_axis (fleet)   the configured up axis explains the poses: fails when every body is off
//                     the floor or tilted as read, but on the floor and level under the other
//                     axis (a Y-up stream read as Z-up puts the floor on a wall)
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "skein/core/drone_link.hpp"
#include "skein/core/geometry.hpp"

namespace skein::core {

/// What preflight knows of one drone. Ages are seconds before "now" (the caller's clock).
struct PreflightDrone {
  std::string name;
  // The Tello link (tello::Telemetry).
  LinkState link = LinkState::connecting;
  bool sdk_mode = false;
  bool has_state = false;  // at least one state datagram parsed
  double state_hz = 0;     // tello::LinkQuality::state_hz: datagrams over the last window / window
  double state_stream_s = 0;  // how long the current state stream has run (0: none)
  double state_age_s = -1;    // since the last state datagram (-1: never)
  int battery_pct = -1;       // -1: unknown
  int tof_cm = 0, h_cm = 0;
  // The mocap body.
  bool bound = false;
  std::string binding_problem;   // core::describe() of an unbound binding ("" when bound)
  bool has_sample = false;       // a sample was ever written
  bool tracking_valid = false;   // the latest sample is tracking-valid
  double sample_age_s = -1;      // since the latest sample was received
  Vec3 position = Vec3::Zero();  // the latest sample, Skein's Z-up world as configured
  Quat orientation = Quat::Identity();
  double mocap_rate_hz = 0;         // mocap::BodyStats::rate_hz
  double mocap_latency_ms = 0;      // mocap::BodyStats::latency_ms
  std::uint64_t mocap_samples = 0;  // mocap::BodyStats::samples (0: no rate measured yet)
  // Who the drone is: a problem another part found (a serial mismatch, ...); nullptr = fine.
  const char* identity_problem = nullptr;
  bool identity_pending = false;  // the serial is still being asked or swept for (settling)
};

/// The `preflight:` config section: the thresholds.
struct PreflightParams {
  double battery_margin_pct = 5;              // above safety.battery_floor_pct
  double floor_tolerance_m = 0.15;            // |z - geofence_min.z| on the ground
  double max_tilt_rad = 0.17453292519943295;  // 10 deg
  double min_state_hz = 5;                    // the firmware sends ~10 Hz
  double max_state_age_s = 1.0;               // the last state datagram at most this old
  double max_body_age_s = 0.2;                // the latest mocap sample at most this old
  double mocap_min_rate_ratio = 0.5;          // of mocap.rate_hz
  double mocap_max_latency_ms = 50;
  // How long `start` waits for checks that fail only because a measurement is too young
  // (PreflightCheck::settling) before it refuses.
  double settle_s = 3.0;
};

/// The limits preflight takes from the rest of the config (config::preflight_limits).
struct PreflightLimits {
  Vec3 geofence_min = Vec3(-3, -3, 0);
  Vec3 geofence_max = Vec3(3, 3, 2.5);
  double min_separation_m = 0.5;
  double battery_floor_pct = 15;
  double mocap_rate_hz = 120;   // mocap.rate_hz, the expected stream rate
  UpAxis up_axis = UpAxis::Z;   // mocap.up_axis, how the poses were converted
  int airborne_tof_cm = 30;     // the Tello link's own rule (tello::LinkParams::airborne_tof_cm)
  double state_window_s = 2.0;  // tello::LinkQuality::kStateWindowNs
};

struct PreflightCheck {
  std::string name;   // "battery"
  std::string drone;  // "uav2"; "" = the whole fleet
  bool pass = false;
  std::string measured;  // "12 % < 20 %"
  std::string advice;    // "charge or swap the battery"
  // Fails only because a measurement is too young (a state stream that just started, a link
  // still connecting): it may pass within a second or two. `start` waits for these.
  bool settling = false;
};

/// A state stream younger than this is not rated yet (fails, settling).
inline constexpr double kMinStateSpanS = 0.5;

/// Every check, for every drone (config order, checks in the header's order), then the fleet
/// checks. Not control-loop safe (allocates).
std::vector<PreflightCheck> run_preflight(std::span<const PreflightDrone> drones,
                                          const PreflightParams& params,
                                          const PreflightLimits& limits);

/// True when every check passes.
bool preflight_pass(std::span<const PreflightCheck> checks) noexcept;
/// True when some check fails and every failing one is settling (waiting may help).
bool preflight_settling(std::span<const PreflightCheck> checks) noexcept;
/// The failed checks as one line: "battery uav2: 12 % < 20 % (charge or swap the battery); ...".
std::string preflight_failures(std::span<const PreflightCheck> checks);

}  // namespace skein::core
