// skein-sim's configuration: the shared lab description (drones, mocap, tello: the same file the
// daemon reads) plus the `sim:` section only the simulator reads. Loading happens once at start;
// never in a control loop.
#pragma once

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <string>
#include <vector>

#include "skein/config/config.hpp"
#include "skein/sim/spread.hpp"
#include "skein/sim/tello_drone.hpp"
#include "skein/sim/world.hpp"

namespace skein::sim {

/// A drone named in the `sim:` section (sim.access_point, sim.plain_tello), with where it was
/// written: the names are checked against the lab's drones once those are known.
struct NamedDrone {
  std::string drone;
  std::string ip;  // sim.access_point: the access-point address; "" otherwise
  YAML::Mark mark;
};

/// The `sim:` section (every key optional; see config/sim.yaml for the documented defaults).
struct SimSettings {
  Dynamics dynamics;          // sim.dynamics.*
  DynamicsSpread spread;      // sim.dynamics.spread (absent: off)
  TelloParams tello;          // sim.firmware, sim.tello.*, sim.auto_land_s, sim.battery.*, sim.seed
  double physics_hz = 200.0;  // sim.physics_hz
  double state_hz = 10.0;     // sim.state_hz (Tello telemetry rate)
  double noise_position_m = 0.001;         // sim.noise.position_m (1-sigma, per axis)
  double noise_orientation_rad = 0.002;    // sim.noise.orientation_rad (1-sigma, small rotation)
  double mocap_latency_s = 0.0;            // sim.mocap_latency_s: poses are this old when sent
  core::UpAxis up_axis = core::UpAxis::Z;  // sim.up_axis (default: mocap.up_axis of the lab)
  std::string natnet_version = "3.0";      // sim.natnet_version: 3.0, 3.1, 4.0, 4.1
  // sim.natnet.ids: the streaming ids the simulated Motive gives the drones' bodies, in drone
  // order ([11, 12, 13]) or `shuffle` (a seeded permutation of 1..N); default: each drone's
  // body_id, else its position 1..N. Names are always the configured body names.
  std::vector<int> natnet_ids;
  bool natnet_shuffle = false;
  std::string ground_truth;              // sim.ground_truth: CSV path ("" = none)
  std::string truth_file;                // sim.truth_file: dynamics truth JSON path ("" = none)
  std::string scenario;                  // sim.scenario: fault scenario YAML ("" = none)
  std::string control_ip = "127.0.0.1";  // sim.control: "ip:port" of the fault endpoint (UDP)
  int control_port = 9900;
  double reboot_silent_s = 3.0;   // sim.reboot_silent_s: default silence of `reboot`
  double start_spacing_m = 1.0;   // sim.start_spacing_m: drones start on a grid this far apart
  std::uint32_t seed = 1;         // sim.seed: noise and packet-loss random seed
  bool vrpn_answer_pings = true;  // sim.vrpn.answer_pings: pong each VRPN ping (servers do)
  // sim.access_point: {drone: ip}: these drones start in access-point mode at ip (loopback 127.x,
  // no drone's station address) until `ap` reboots them into station mode at their `ip`.
  std::vector<NamedDrone> access_point;
  std::vector<NamedDrone> plain_tello;  // sim.plain_tello: [drone]: plain Tellos (SDK 1.3)
};

struct SimConfig {
  config::Config lab;
  SimSettings sim;
};

/// Parses a `sim:` node. Throws std::runtime_error listing every problem as
/// "file:line:col: sim.key: rule". A null node gives the defaults.
SimSettings parse_sim_settings(const YAML::Node& sim, const std::string& file,
                               core::UpAxis lab_up_axis);

/// Loads the lab file (shared sections + `sim:`). Throws std::runtime_error with all errors,
/// among them every drone without an `ip` (the sim binds each one there) and a name in
/// sim.access_point / sim.plain_tello that is no drone of the lab.
SimConfig load_sim_config(const std::string& path);

/// The simulated lab's address of its n-th drone (1-based, 1..core::kMaxDrones), each owning UDP
/// 8889 there as a Tello in station mode does: 240 drones per 127.0.X.0/24, host bytes 11..250.
/// uav1..uav240 = 127.0.0.11..127.0.0.250 (as before the fleet cap rose), uav241 = 127.0.1.11,
/// uav481 = 127.0.2.11, ..., uav1024 = 127.0.4.74. Host bytes 0..10 (the daemon's 127.0.0.1, the
/// sim's mocap 127.0.0.2) and 251..255 (skein-bench's server 127.0.0.251, broadcast) stay free.
/// skein-sim's --drones and skein-bench's lab both use it. Throws std::invalid_argument if n is
/// not in 1..core::kMaxDrones.
std::string lab_drone_ip(int n);

/// Replaces the drones with n generated ones: uav1..uavN at lab_drone_ip(1..N), body ids 1..N.
/// Throws std::invalid_argument if n is not in 1..core::kMaxDrones.
void set_drone_count(config::Config& lab, int n);

/// The lab's drones as a JSON array, in config order, one object per drone: {"name", "ip",
/// "serial", "body_id", "body_name"} (skein-sim --print-drones: tools/demo takes its drones from
/// it, so the addresses have one source, lab_drone_ip).
std::string drones_json(const config::Config& lab);

/// Parses "ip:port" (IPv4, port 1..65535). Throws std::invalid_argument naming the problem.
void parse_endpoint(const std::string& text, std::string& ip, int& port);

}  // namespace skein::sim
