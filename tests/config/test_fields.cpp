// The field tables (src/config/fields.hpp): each section's known keys are its table's keys (the
// lists below are the ones the readers named before the tables), the config's enum name tables
// round-trip, and get_enum over a table lists the names in the table's order.
#include <catch2/catch.hpp>

#include <string>
#include <string_view>
#include <vector>

#include "../../src/config/sections.hpp"
#include "skein/config/names.hpp"

using namespace skein::config;
using namespace skein::config::detail;
using Keys = std::vector<std::string_view>;

TEST_CASE("config fields: each section's table has exactly the section's keys, in order") {
  CHECK(keys_of(mocap_fields()) == Keys{"protocol", "server_ip", "local_ip", "command_port",
                                        "data_port", "vrpn_port", "multicast", "multicast_group",
                                        "multicast_interface", "rate_hz", "up_axis"});
  CHECK(keys_of(tello_fields()) ==
        Keys{"local_ip", "command_local_port", "state_port", "drone_port", "command_timeout_s",
             "takeoff_timeout_s", "retries", "keepalive_s", "discovery_interval_s", "discovery"});
  CHECK(keys_of(loop_fields()) == Keys{"rate_hz", "align_to_mocap", "sched_fifo", "priority",
                                       "nice", "frame_spin_us", "rc_chunk", "cpu"});
  CHECK(keys_of(io_fields()) == Keys{"cpu"});
  const LoopConfig loop;
  CHECK(keys_of(gains_fields(loop)) == Keys{"kp", "ki", "kd", "u_max", "nu", "e_max", "i_max", "kb",
                                            "d_cutoff_hz", "anti_windup"});
  CHECK(keys_of(control_fields(loop)) == Keys{"xy", "z", "yaw", "leader_feedforward", "predictor",
                                              "tuning", "auto_tuning", "model", "calibration",
                                              "takeoff_altitude_m", "transition_s",
                                              "transition_max_speed_mps", "form_up_s"});
  CHECK(keys_of(safety_fields()) == Keys{"mocap_hover_timeout_s", "mocap_land_timeout_s",
                                         "leader_hold_timeout_s", "leader_land_timeout_s",
                                         "geofence_min", "geofence_max", "geofence_lookahead_s",
                                         "min_separation_m", "battery_floor_pct", "max_speed_mps",
                                         "max_tilt_deg", "link_timeout_s"});
  CHECK(keys_of(flight_checks_fields()) ==
        Keys{"staggered_takeoff", "takeoff_rise_m", "identity_timeout_s", "telemetry_check",
             "telemetry_window_s", "telemetry_max_age_s", "height_tolerance_m",
             "velocity_tolerance_mps", "vg_unit_mps", "yaw_rate_tolerance_rad_s",
             "yaw_rate_baseline_s"});
  CHECK(keys_of(preflight_fields()) == Keys{"battery_margin_pct", "floor_tolerance_m",
                                            "max_tilt_deg", "min_state_hz", "max_state_age_s",
                                            "max_body_age_s", "mocap_min_rate_ratio",
                                            "mocap_max_latency_ms", "settle_s"});
  CHECK(keys_of(control_socket_fields()) == Keys{"path", "group"});
  CHECK(keys_of(flight_log_fields()) == Keys{"enabled", "directory", "tick_every"});
  CHECK(keys_of(drone_fields()) == Keys{"name", "ip", "serial", "body_id", "body_name"});
  CHECK(keys_of(slot_fields()) == Keys{"lx", "ly", "dz", "dyaw_deg"});
}

TEST_CASE("config fields: an unknown key is refused with the table's keys as the allowed list") {
  Reader r("<t>");
  FlightLogConfig f;
  REQUIRE(read_fields(r, YAML::Load("{enabled: true, directroy: /x}"), "flight_log",
                      flight_log_fields(), f));
  REQUIRE(r.errors().size() == 1);
  CHECK(r.errors()[0].path == "flight_log.directroy");
  CHECK(r.errors()[0].message ==
        "unknown key 'directroy' (did you mean 'directory'?); allowed: enabled, directory, "
        "tick_every");
}

TEST_CASE("config fields: read_fields reads every key of a table and reports which were read") {
  Reader r("<t>");
  const YAML::Node n = YAML::Load("{enabled: false}");
  FlightLogConfig f;
  const auto got = read_fields(r, n, "flight_log", flight_log_fields(), f);
  REQUIRE(got.has_value());
  CHECK((*got)("enabled"));
  CHECK_FALSE((*got)("directory"));
  CHECK_FALSE(f.enabled);
  CHECK(f.directory == FlightLogConfig{}.directory);
  CHECK(r.ok());
  CHECK_FALSE(read_fields(r, YAML::Load("[1, 2]"), "flight_log", flight_log_fields(), f));
}

TEST_CASE("config names: every table round-trips, get_enum lists a table's names in order") {
  const auto trip = [](const auto& table) {
    for (const auto& [value, name] : table) {
      CHECK(skein::core::name_of(table, value) == name);
      CHECK(skein::core::parse(table, name) == value);
    }
    CHECK_FALSE(skein::core::parse(table, "nope").has_value());
  };
  trip(kMocapProtocolNames);
  trip(kUpAxisNames);
  trip(kGeneratedShapeNames);
  trip(kTrajectoryKindNames);
  CHECK(skein::core::name_of(kGeneratedShapeNames, FormationShape::listed) == "?");

  Reader r("<t>");
  MocapProtocol m = MocapProtocol::natnet;
  CHECK_FALSE(
      r.get_enum(YAML::Load("{protocol: dds}"), "mocap", "protocol", m, kMocapProtocolNames));
  REQUIRE(r.errors().size() == 1);
  CHECK(r.errors()[0].message == "must be one of natnet|vrpn (got 'dds')");
  CHECK(r.get_enum(YAML::Load("{protocol: vrpn}"), "mocap", "protocol", m, kMocapProtocolNames));
  CHECK(m == MocapProtocol::vrpn);
}
