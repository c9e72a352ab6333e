// Private to src/config: one reader per config section. Each reports its errors to the Reader
// and fills its part of the Config with validated values (defaults kept where a key is absent or
// bad). Cross-section rules need the sections they refer to read first; loader.cpp orders them.
// Not control-loop safe (allocates).
#pragma once

#include <yaml-cpp/yaml.h>

#include "fields.hpp"
#include "skein/config/config.hpp"
#include "skein/config/loader.hpp"

namespace skein::config::detail {

/// Names usable in commands and file names: letters, digits, '_' and '-'.
bool is_plain_name(const std::string& s) noexcept;
/// An IPv4 host address: not 0.0.0.0, not broadcast, not multicast.
bool is_unicast_ipv4(const std::string& s) noexcept;
/// Whether s is an IPv4 multicast address (224.0.0.0/4).
bool is_multicast_ipv4(const std::string& s) noexcept;

// The field tables (fields.hpp) of the sections: their keys are the sections' known keys.
const Fields<MocapConfig>& mocap_fields();
const Fields<TelloConfig>& tello_fields();
const Fields<LoopConfig>& loop_fields();
/// The gains of one axis (control.xy, ...); `loop` for the d_cutoff_hz rule.
Fields<core::PidGains> gains_fields(const LoopConfig& loop);
Fields<ControlConfig> control_fields(const LoopConfig& loop);
const Fields<SafetyConfig>& safety_fields();
const Fields<ControlSocketConfig>& control_socket_fields();
const Fields<FlightLogConfig>& flight_log_fields();
const Fields<DroneConfig>& drone_fields();
/// A slot written as a map ({lx, ly, dz, dyaw_deg}) in a formation's `slots:`.
const Fields<core::Slot>& slot_fields();

void read_drones(Reader& r, const YAML::Node& node, Config& c);
void read_leader(Reader& r, const YAML::Node& root, Config& c);  // after read_drones
void read_mocap(Reader& r, const YAML::Node& node, MocapConfig& m);
void read_tello(Reader& r, const YAML::Node& node, TelloConfig& t);
void read_loop(Reader& r, const YAML::Node& node, const MocapConfig& mocap, LoopConfig& l);
void read_control(Reader& r, const YAML::Node& node, const LoopConfig& loop, ControlConfig& c);
void read_safety(Reader& r, const YAML::Node& node, SafetyConfig& s);
void read_control_socket(Reader& r, const YAML::Node& node, ControlSocketConfig& s);
void read_flight_log(Reader& r, const YAML::Node& node, FlightLogConfig& f);
/// After drones, leader and safety.
void read_formations(Reader& r, const YAML::Node& root, Config& c);
/// After safety and control.
void read_trajectories(Reader& r, const YAML::Node& root, Config& c);

}  // namespace skein::config::detail
