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
const Fields<IoConfig>& io_fields();
/// The CPUs this machine has (sysconf _SC_NPROCESSORS_CONF): the bound of loop.cpu and io.cpu.
int machine_cpus() noexcept;
/// The gains of one axis (control.xy, ...); `loop` for the d_cutoff_hz rule.
Fields<core::PidGains> gains_fields(const LoopConfig& loop);
Fields<ControlConfig> control_fields(const LoopConfig& loop);
/// A model axis ({k, k_neg, tau_s, delay_s}) and control.auto_tuning.
const Fields<core::AxisModel>& axis_model_fields();
const Fields<core::TuningRule>& auto_tuning_fields();
/// A drone model: a map of axes x, y, z, yaw, each optional (absent: the value kept). True when
/// no error was reported.
bool read_drone_model(Reader& r, const YAML::Node& n, const std::string& p, core::DroneModel& m);
/// The axes x, y, z, yaw of a map that was checked for unknown keys already.
bool read_model_axes(Reader& r, const YAML::Node& n, const std::string& p, core::DroneModel& m);
/// control.calibration: after drones and control. Fills every drone's model (its calibration
/// entry, else control.model) and control.calibration_path/_status. Errors in the calibration
/// file are reported with its own name and positions.
void read_calibration(Reader& r, const YAML::Node& control, Config& c);
/// A whole file as text; "" on success, else what went wrong ("cannot open: No such file").
std::string read_text_file(const std::string& path, std::string& text);
const Fields<SafetyConfig>& safety_fields();
const Fields<core::FlightCheckParams>& flight_checks_fields();
const Fields<PreflightConfig>& preflight_fields();
const Fields<ControlSocketConfig>& control_socket_fields();
const Fields<FlightLogConfig>& flight_log_fields();
const Fields<DroneConfig>& drone_fields();
const Fields<DdsConfig>& dds_fields();
/// A slot written as a map ({lx, ly, dz, dyaw_deg}) in a formation's `slots:`.
const Fields<core::Slot>& slot_fields();

void read_drones(Reader& r, const YAML::Node& node, Config& c);
void read_leader(Reader& r, const YAML::Node& root, Config& c);  // after read_drones
/// A drone named by serial alone needs tello.discovery (after read_drones and read_tello).
void check_discovery(Reader& r, const YAML::Node& root, const Config& c);
void read_mocap(Reader& r, const YAML::Node& node, MocapConfig& m);
void read_tello(Reader& r, const YAML::Node& node, TelloConfig& t);
void read_loop(Reader& r, const YAML::Node& node, const MocapConfig& mocap, LoopConfig& l);
void read_io(Reader& r, const YAML::Node& node, IoConfig& io);
void read_control(Reader& r, const YAML::Node& node, const LoopConfig& loop, ControlConfig& c);
void read_safety(Reader& r, const YAML::Node& node, SafetyConfig& s);
void read_flight_checks(Reader& r, const YAML::Node& node, core::FlightCheckParams& f);
void read_preflight(Reader& r, const YAML::Node& node, PreflightConfig& p);
void read_control_socket(Reader& r, const YAML::Node& node, ControlSocketConfig& s);
void read_flight_log(Reader& r, const YAML::Node& node, FlightLogConfig& f);
/// `dds:` from the root (src/config/dds.cpp): an error in a build without DDS.
void read_dds(Reader& r, const YAML::Node& root, DdsConfig& d);
/// The `dds.remote_leader` scalar as written ("" = none): read_leader takes it as the leader when
/// `leader:` is absent, and accepts it as a leader that is none of the drones.
std::string remote_leader_of(const YAML::Node& root);
/// dds.remote_leader against the rest (after read_dds): none of the drones, the config's leader,
/// DDS enabled.
void check_remote_leader(Reader& r, const YAML::Node& root, const Config& c);
/// After drones, leader and safety.
void read_formations(Reader& r, const YAML::Node& root, Config& c);
/// After safety and control.
void read_trajectories(Reader& r, const YAML::Node& root, Config& c);

}  // namespace skein::config::detail
