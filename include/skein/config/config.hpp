// The configuration of a Skein lab, read from YAML (config/skein.yaml, config/sim.yaml).
// Both skeind and skein-sim read the same file: the lab (drones, mocap) is shared; the `sim:`
// section is only read by skein-sim (sim/sim_config.cpp reads it from the file itself).
// Value types only; loading and validation live in loader.hpp. Never used from the loop except
// as plain values copied in before the loop starts (or swapped in at a reload).
// The arrow: config depends on the parts, never the reverse. A section that is exactly one
// part's options is an alias of that part's struct (mocap:, loop:); the others map onto the
// parts' options in config/to_parts.hpp. No yaml-cpp here (loader.hpp is the reader).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "skein/core/axis_model.hpp"
#include "skein/core/flight_checks.hpp"
#include "skein/core/formation.hpp"
#include "skein/core/geometry.hpp"
#include "skein/core/pid.hpp"
#include "skein/core/preflight.hpp"
#include "skein/core/trajectory.hpp"
#include "skein/core/tuning.hpp"
#include "skein/daemon/loop_options.hpp"
#include "skein/dds/options.hpp"
#include "skein/mocap/options.hpp"
#include "skein/tello/options.hpp"

namespace skein::config {

struct DroneConfig {
  std::string name;    // "uav1"
  std::string ip;      // the drone's IPv4 address (station mode); it listens on UDP 8889.
                       // "" = found by its serial (tello.discovery sweeps for it)
  std::string serial;  // its `sn?` reply; "" = not checked. With ip: the drone there must be it
  // The mocap body. NatNet binds body_name through the server's model definitions and body_id
  // by id; both given: they must agree. Neither: body_name is the drone's name (never the
  // position in the list). body_id alone: bound by id, body_name empty (VRPN: the drone's name).
  int body_id = -1;       // NatNet streaming id; -1 = not configured
  std::string body_name;  // NatNet model name / VRPN tracker name; "" = not configured
  // The drone's dynamics (core/axis_model.hpp): its entry in control.calibration, else
  // control.model (the loader fills it).
  core::DroneModel model;
  bool calibrated = false;  // the model came from the calibration file
};

/// The `mocap:` section is the mocap part's options.
using MocapProtocol = mocap::Protocol;
using MocapConfig = mocap::SourceOptions;

/// The `tello:` section is the Tello part's options (FleetIo adds safety.link_timeout_s to
/// them: config/to_parts.hpp).
using TelloConfig = tello::TelloOptions;

/// The `loop:` section is the control loop's options.
using LoopConfig = daemon::LoopOptions;

/// control.tuning.
enum class TuningMode { manual, auto_ };

/// Gains per axis. x/y act in the follower's body frame (eq. 7-9), z on altitude, yaw on the
/// yaw error to the leader's yaw plus the slot offset. Outputs are Tello rc units (-100..100).
struct ControlConfig {
  core::PidGains xy;
  core::PidGains z;
  core::PidGains yaw;
  bool leader_feedforward = false;  // the slot's motion through the inverse model (off: the paper's
                                    // law as written)
  bool predictor = false;  // delay compensation: the law acts on the state predicted d ahead
  TuningMode tuning = TuningMode::manual;  // auto: kp, ki, kd from each drone's model (SIMC)
  core::TuningRule auto_tuning;            // closed_loop_s, residual_delay_s (predictor: copied)
  core::DroneModel model;          // the nominal model: a drone without a calibration flies on it
  std::string calibration;         // the calibration file (skeinctl identify writes it); "" = none.
                                   // Relative paths: to the config file's folder.
  std::string calibration_path;    // loader: the resolved path ("" = none configured)
  std::string calibration_status;  // loader: "3 drones from F", "F not found: nominal model", ""
  double takeoff_altitude_m = 1.0;        // formation altitude after takeoff
  double transition_s = 3.0;              // formation-switch transition time (the shortest)
  double transition_max_speed_mps = 1.0;  // a longer switch keeps every path under this peak
  double form_up_s = 4.0;                 // time allowed to form up before the leader starts moving
};

/// How a formation's slots are made: listed in the config (`slots:`), or generated for however
/// many followers there are (`generate:`) by core's make_* functions, which the daemon calls.
enum class FormationShape { listed, v, column, line, circle, triangle };

/// A formation as the config names it. `drones[i]` takes `slots[i]` initially; the list may be
/// empty for a generated formation (`generate:`), in which case followers take slots in order.
struct FormationSpec {
  std::string name;
  std::vector<std::string> drones;
  std::vector<core::Slot> slots;
  FormationShape shape = FormationShape::listed;  // not listed: drones and slots are empty
  double spacing = 0.0;  // generated: neighbour spacing (m); for `circle` the circle's radius (m)
};

struct SafetyConfig {
  double mocap_hover_timeout_s = 0.3;  // follower mocap lost beyond this -> hover (rc 0 0 0 0)
  double mocap_land_timeout_s = 1.5;   // ... beyond this -> land
  double leader_hold_timeout_s = 0.3;  // leader lost beyond this -> every drone holds
  double leader_land_timeout_s = 2.0;  // ... beyond this -> every drone lands
  core::Vec3 geofence_min = core::Vec3(-3, -3, 0);
  core::Vec3 geofence_max = core::Vec3(3, 3, 2.5);
  double geofence_lookahead_s = 0.5;  // "about to leave": position + velocity * lookahead
  double min_separation_m = 0.5;      // centre to centre
  double battery_floor_pct = 15.0;
  double max_speed_mps = 3.0;   // plausibility: faster pose jumps are rejected
  double max_tilt_rad = 1.4;    // plausibility: a tilt no Tello can fly
  double link_timeout_s = 3.0;  // no state/reply for this long -> link lost
};

/// The `preflight:` section is core's preflight thresholds (the limits it also needs come from
/// safety: and mocap: through config::preflight_limits).
using PreflightConfig = core::PreflightParams;

struct ControlSocketConfig {
  std::string path = "/run/skein/skeind.sock";
  std::string group;  // group allowed besides root; empty: root and the daemon's own user
};

/// `io:`: the Tello fleet I/O's asio thread (FleetIo, "skein-io"), pinned to a CPU or not.
struct IoConfig {
  int cpu = -1;  // -1 = not pinned
};

struct FlightLogConfig {
  bool enabled = true;
  std::string directory = "/var/lib/skein/flights";
  int tick_every = 1;  // each drone's ticks.csv row every N-th tick (events, timing: every tick)
};

/// The `dds:` section is the DDS bridge's options (dds/options.hpp).
using DdsConfig = dds::DdsOptions;

struct Config {
  std::string source_file;
  std::vector<DroneConfig> drones;
  std::string leader;  // name of the leader drone
  MocapConfig mocap;
  TelloConfig tello;
  LoopConfig loop;
  IoConfig io;
  ControlConfig control;
  std::vector<FormationSpec> formations;
  std::vector<core::TrajectorySpec> trajectories;
  std::string default_formation;
  std::string default_trajectory;
  SafetyConfig safety;
  core::FlightCheckParams flight_checks;  // `flight_checks:` (staggered takeoff, telemetry)
  PreflightConfig preflight;
  ControlSocketConfig control_socket;
  FlightLogConfig flight_log;
  DdsConfig dds;  // `dds:` (dds/options.hpp)

  /// Index of the named drone, or -1. Cheap (linear over a handful of drones).
  int drone_index(const std::string& name) const noexcept {
    for (std::size_t i = 0; i < drones.size(); ++i)
      if (drones[i].name == name) return static_cast<int>(i);
    return -1;
  }
};

}  // namespace skein::config
