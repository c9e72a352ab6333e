// The `flight_checks:` section (core::FlightCheckParams): defaults, values read, and each rule
// broken once with its file:line:col error.
#include "test_loader_helpers.hpp"

using namespace skein::config;
using namespace skein::config::test;

TEST_CASE("flight_checks: absent keeps the core's defaults, written values are read") {
  const LoadResult base = load_config_string(kBase, "base.yaml");
  REQUIRE(base.ok());
  const skein::core::FlightCheckParams def;
  CHECK(base.config->flight_checks.staggered_takeoff == def.staggered_takeoff);
  CHECK(base.config->flight_checks.takeoff_rise_m == def.takeoff_rise_m);
  const std::string text =
      edit(kBase, "control_socket:\n",
           "flight_checks:\n  staggered_takeoff: false\n  takeoff_rise_m: 0.2\n"
           "  telemetry_check: false\n  vg_unit_mps: 0.01\n"
           "  yaw_rate_tolerance_rad_s: 0.8\ncontrol_socket:\n");
  const LoadResult r = load_config_string(text, "fc.yaml");
  INFO(format_errors(r.errors));
  REQUIRE(r.ok());
  const auto& f = r.config->flight_checks;
  CHECK_FALSE(f.staggered_takeoff);
  CHECK(f.takeoff_rise_m == 0.2);
  CHECK_FALSE(f.telemetry_check);
  CHECK(f.vg_unit_mps == 0.01);
  CHECK(f.yaw_rate_tolerance_rad_s == 0.8);
  CHECK(f.height_tolerance_m == def.height_tolerance_m);
}

TEST_CASE("flight_checks: bad values are reported at the value") {
  const Rule rules[] = {
      {"rise > 0", "control_socket:\n", "flight_checks:\n  takeoff_rise_m: 0\ncontrol_socket:\n",
       "flight_checks.takeoff_rise_m", "takeoff_rise_m: 0", "0", "in (0, 5]"},
      {"flag", "control_socket:\n", "flight_checks:\n  staggered_takeoff: often\ncontrol_socket:\n",
       "flight_checks.staggered_takeoff", "often", "often", "expected true or false"},
      {"vg unit", "control_socket:\n", "flight_checks:\n  vg_unit_mps: 2\ncontrol_socket:\n",
       "flight_checks.vg_unit_mps", "vg_unit_mps: 2", "2", "in (0, 1]"},
      {"unknown key", "control_socket:\n", "flight_checks:\n  window_s: 1\ncontrol_socket:\n",
       "flight_checks.window_s", "window_s: 1", "window_s", "unknown key"},
  };
  for (const Rule& rule : rules) check_rule(rule);
}
