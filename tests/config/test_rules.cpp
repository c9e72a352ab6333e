// Each validation rule broken once in kBase: an error with the right path, line, column and a
// message naming the rule.
#include <cmath>

#include "../../src/config/sections.hpp"
#include "test_loader_helpers.hpp"

using namespace skein::config;
using namespace skein::config::test;

TEST_CASE("base config loads with the values written") {
  const LoadResult r = load_config_string(kBase, "base.yaml");
  INFO(format_errors(r.errors));
  REQUIRE(r.ok());
  const Config& c = *r.config;
  CHECK(c.source_file == "base.yaml");
  REQUIRE(c.drones.size() == 3);
  CHECK(c.drones[2].ip == "127.0.0.13");
  CHECK(c.drones[2].body_id == 3);
  CHECK(c.drones[2].body_name.empty());  // body_id alone binds by id: no name is made up
  CHECK(c.leader == "uav1");
  CHECK(c.tello.command_local_port == 9889);
  REQUIRE(c.formations.size() == 3);
  const FormationSpec& col = c.formations[1];
  CHECK(col.name == "column");
  REQUIRE(col.drones == std::vector<std::string>{"uav2", "uav3"});
  CHECK(col.slots[1].lx == -1.8);
  CHECK(col.slots[1].dz == 0.2);
  CHECK(col.slots[1].dyaw == Approx(M_PI / 2));  // degrees in the file, radians in Config
  CHECK(col.shape == FormationShape::listed);
  const FormationSpec& wide = c.formations[2];
  CHECK(wide.shape == FormationShape::v);
  CHECK(wide.spacing == 0.9);
  CHECK(wide.drones.empty());
  CHECK(wide.slots.empty());
  REQUIRE(c.trajectories.size() == 3);
  CHECK(c.trajectories[1].kind == skein::core::TrajectoryKind::circle);
  CHECK(c.trajectories[2].waypoints.size() == 3);
  CHECK(c.trajectories[2].waypoints[1].y() == -1.0);
  CHECK(c.default_formation == "column");
  CHECK(c.default_trajectory == "circle");
  CHECK(c.control.xy.kd == 30);
  CHECK(c.control.xy.anti_windup == skein::core::AntiWindup::multi_type);
  CHECK(c.control.z.d_cutoff_hz == 5);
  CHECK(c.control_socket.group.empty());
  CHECK_FALSE(c.flight_log.enabled);
  // (Config no longer keeps the raw `sim:` node: skein-sim reads it itself, sim_config.cpp.)
}

TEST_CASE("wrong types are reported at the value") {
  const Rule rules[] = {
      {"string for a number", "  rate_hz: 50", "  rate_hz: fast", "loop.rate_hz", "fast", "fast",
       "expected a number"},
      {"list for a map",
       "mocap:\n  protocol: natnet\n  server_ip: 127.0.0.2\n  rate_hz: 120\n  up_axis: z\n",
       "mocap: [natnet]\n", "mocap", "[natnet]", "[natnet]", "expected a map"},
      {"bool", "enabled: false", "enabled: maybe", "flight_log.enabled", "maybe", "maybe",
       "expected true or false"},
      {"integer", "command_local_port: 9889", "command_local_port: 98.5",
       "tello.command_local_port", "98.5", "98.5", "expected an integer"},
      {"vec3 length", "geofence_min: [-3, -3, 0]", "geofence_min: [-3, -3]", "safety.geofence_min",
       "[-3, -3]", "[-3, -3]", "[x, y, z]"},
      {"map for a list",
       "  - {name: uav1, ip: 127.0.0.11, body_id: 1}\n  - {name: uav2, ip: "
       "127.0.0.12, body_id: 2}\n  - {name: uav3, ip: 127.0.0.13, body_id: 3}\n",
       "  uav1: {ip: 127.0.0.11}\n", "drones", "uav1: {ip", "uav1", "expected a list"},
      {"null number", "yaw: {kp: 70}", "yaw: {kp: }", "control.yaw.kp", "yaw: {kp: }", "kp",
       "no value"},
  };
  for (const Rule& rule : rules) check_rule(rule);
}

TEST_CASE("unknown keys are reported with a suggestion") {
  const Rule rules[] = {
      {"typo in gains", "kd: 30", "kdd: 30", "control.xy.kdd", "kdd: 30", "kdd",
       "did you mean 'kd'"},
      {"typo in a section", "safety:\n", "saftey:\n", "saftey", "saftey:", "saftey",
       "did you mean 'safety'"},
      {"unknown drone key", "{name: uav2, ip: 127.0.0.12, body_id: 2}",
       "{name: uav2, ip: 127.0.0.12, bodyid: 2}", "drones[1].bodyid", "bodyid", "bodyid",
       "unknown key 'bodyid'"},
      {"key not used by the trajectory kind", "{kind: hover, center: [0, 0, 1.0]}",
       "{kind: hover, center: [0, 0, 1.0], radius: 2}", "trajectories.hover.radius",
       "1.0], radius: 2}", "2}", "not used by kind hover"},
      {"duplicate key", "  rate_hz: 50\n", "  rate_hz: 50\n  rate_hz: 60\n", "loop.rate_hz",
       "  rate_hz: 60", "rate_hz", "duplicate key"},
  };
  for (const Rule& rule : rules) check_rule(rule);
}

TEST_CASE("ranges are enforced") {
  const Rule rules[] = {
      {"rate > 0", "  rate_hz: 50", "  rate_hz: 0", "loop.rate_hz", "  rate_hz: 0", "0",
       "must be in (0, 1000]"},
      {"port", "command_local_port: 9889", "command_local_port: 70000", "tello.command_local_port",
       "70000", "70000", "in [1, 65535]"},
      {"timeout > 0", "  state_port: 8890\n", "  state_port: 8890\n  command_timeout_s: -0.25\n",
       "tello.command_timeout_s", "-0.25", "-0.25", "in (0, 60]"},
      {"gain >= 0", "kp: 60", "kp: -60", "control.xy.kp", "-60", "-60", ">= 0"},
      {"nu in (0, 1)", "nu: 0.7", "nu: 1.0", "control.xy.nu", "nu: 1.0", "1.0", "in (0, 1)"},
      {"u_max in (0, 100]", "u_max: 60", "u_max: 150", "control.xy.u_max", "150", "150",
       "in (0, 100]"},
      {"battery floor", "  min_separation_m: 0.5\n",
       "  min_separation_m: 0.5\n  battery_floor_pct: 120\n", "safety.battery_floor_pct",
       "battery_floor_pct: 120", "120", "in [0, 100]"},
      {"geofence min < max", "geofence_max: [3, 3, 2.5]", "geofence_max: [3, -4, 2.5]",
       "safety.geofence_max", "[3, -4, 2.5]", "[3", "geofence_min.y (-3) must be less than"},
      {"min separation > 0", "min_separation_m: 0.5", "min_separation_m: 0",
       "safety.min_separation_m", "min_separation_m: 0", "0", "in (0, 10]"},
      {"keepalive below the 15 s auto-land", "  state_port: 8890\n",
       "  state_port: 8890\n  keepalive_s: 15\n", "tello.keepalive_s", "keepalive_s: 15", "15",
       "in (0, 15)"},
      {"hover timeout < land timeout", "  min_separation_m: 0.5\n",
       "  min_separation_m: 0.5\n  mocap_hover_timeout_s: 2.0\n", "safety.mocap_hover_timeout_s",
       "hover_timeout_s: 2.0", "2.0", "must be less than mocap_land_timeout_s"},
      {"derivative cut-off below Nyquist", "d_cutoff_hz: 5", "d_cutoff_hz: 30",
       "control.z.d_cutoff_hz", "d_cutoff_hz: 30", "30", "below half the loop rate"},
      {"tilt in degrees", "  min_separation_m: 0.5\n",
       "  min_separation_m: 0.5\n  max_tilt_deg: 120\n", "safety.max_tilt_deg", "max_tilt_deg: 120",
       "120", "in (0, 90]"},
      {"non-finite", "radius: 1.0", "radius: .nan", "trajectories.circle.radius", ".nan", ".nan",
       "finite"},
      {"same local port twice", "command_local_port: 9889", "command_local_port: 8890",
       "tello.state_port", "state_port: 8890", "8890", "must differ from command_local_port"},
      {"socket path absolute", "path: /tmp/skein-config-test.sock", "path: skeind.sock",
       "control_socket.path", "skeind.sock", "skeind.sock", "absolute"},
      {"switch speed > 0", "  yaw: {kp: 70}\n", "  yaw: {kp: 70}\n  transition_max_speed_mps: 0\n",
       "control.transition_max_speed_mps", "transition_max_speed_mps: 0", "0", "in (0, 10]"},
      {"trajectory speed limit", "speed: 0.4", "speed: 4.5", "trajectories.square.speed", "4.5",
       "4.5", "exceeds safety.max_speed_mps"},
  };
  for (const Rule& rule : rules) check_rule(rule);
}

TEST_CASE("loop.cpu and io.cpu: -1 or absent is not pinned, a CPU must exist on this machine") {
  {
    const LoadResult r = load_config_string(kBase, "base.yaml");
    REQUIRE(r.ok());
    CHECK(r.config->loop.cpu == -1);
    CHECK(r.config->io.cpu == -1);
  }
  {
    const std::string text =
        edit(kBase, "  rate_hz: 50\n", "  rate_hz: 50\n  cpu: 0\nio: {cpu: -1}\n");
    const LoadResult r = load_config_string(text, "pin.yaml");
    INFO(format_errors(r.errors));
    REQUIRE(r.ok());
    CHECK(r.config->loop.cpu == 0);
    CHECK(r.config->io.cpu == -1);
  }
  // The first CPU this machine does not have (sysconf), written into each key in turn.
  const std::string missing = std::to_string(skein::config::detail::machine_cpus());
  const Rule rules[] = {
      {"loop.cpu below -1", "  rate_hz: 50\n", "  rate_hz: 50\n  cpu: -2\n", "loop.cpu", "cpu: -2",
       "-2", "integer >= -1"},
      {"loop.cpu a CPU the machine lacks", "  rate_hz: 50\n",
       "  rate_hz: 50\n  cpu: " + missing + "\n", "loop.cpu", "cpu: " + missing, missing,
       "CPU " + missing + " does not exist on this machine (it has " + missing + ": 0.."},
      {"io.cpu a CPU the machine lacks", "  rate_hz: 50\n",
       "  rate_hz: 50\nio:\n  cpu: " + missing + "\n", "io.cpu", "  cpu: " + missing, missing,
       "does not exist on this machine"},
      {"io.cpu not an integer", "  rate_hz: 50\n", "  rate_hz: 50\nio: {cpu: first}\n", "io.cpu",
       "{cpu: first}", "first", "integer"},
      {"io: unknown key", "  rate_hz: 50\n", "  rate_hz: 50\nio: {cpus: 1}\n", "io.cpus",
       "{cpus: 1}", "cpus", "unknown"},
  };
  for (const Rule& rule : rules) check_rule(rule);
}

TEST_CASE("loop.nice: absent is 0, -20..19 is kept, anything else names file:line:col") {
  {
    const LoadResult r = load_config_string(kBase, "base.yaml");
    REQUIRE(r.ok());
    CHECK(r.config->loop.nice == 0);
  }
  {
    const LoadResult r = load_config_string(
        edit(kBase, "  rate_hz: 50\n", "  rate_hz: 50\n  nice: -20\n"), "n.yaml");
    INFO(format_errors(r.errors));
    REQUIRE(r.ok());
    CHECK(r.config->loop.nice == -20);
  }
  const Rule rules[] = {
      {"loop.nice below -20", "  rate_hz: 50\n", "  rate_hz: 50\n  nice: -21\n", "loop.nice",
       "nice: -21", "-21", "in [-20, 19]"},
      {"loop.nice above 19", "  rate_hz: 50\n", "  rate_hz: 50\n  nice: 20\n", "loop.nice",
       "nice: 20", "20", "in [-20, 19]"},
      {"loop.nice not an integer", "  rate_hz: 50\n", "  rate_hz: 50\n  nice: -5.5\n", "loop.nice",
       "nice: -5.5", "-5.5", "integer"},
  };
  for (const Rule& rule : rules) check_rule(rule);
}

TEST_CASE("addresses and enums are checked") {
  const Rule rules[] = {
      {"IPv4", "ip: 127.0.0.12", "ip: 127.0.0.300", "drones[1].ip", "127.0.0.300", "127.0.0.300",
       "IPv4 address"},
      {"drone IP unicast", "ip: 127.0.0.12", "ip: 0.0.0.0", "drones[1].ip", "0.0.0.0", "0.0.0.0",
       "unicast"},
      {"protocol", "protocol: natnet", "protocol: natnett", "mocap.protocol", "natnett", "natnett",
       "natnet|vrpn"},
      {"up axis", "up_axis: z", "up_axis: x", "mocap.up_axis", "up_axis: x", "x", "z|y"},
      {"anti-windup", "anti_windup: multi_type", "anti_windup: multitype", "control.xy.anti_windup",
       "multitype", "multitype", "multi_type"},
      {"trajectory kind", "kind: hover", "kind: hovr", "trajectories.hover.kind", "hovr", "hovr",
       "hover|waypoints|circle|figure8"},
      {"generated shape", "shape: v", "shape: w", "formations.wide.generate.shape", "shape: w", "w",
       "v|column|line|circle|triangle"},
  };
  for (const Rule& rule : rules) check_rule(rule);
}

TEST_CASE("references between sections are resolved") {
  const Rule rules[] = {
      {"leader is a drone", "leader: uav1", "leader: uav9", "leader", "uav9", "uav9",
       "leader must be one of the drones"},
      {"formation names an unknown drone", "      uav3: [-0.8, -0.8]", "      uav4: [-0.8, -0.8]",
       "formations.triangle.slots.uav4", "uav4", "uav4", "unknown drone 'uav4'"},
      {"formation names the leader", "uav2: [-0.9, 0.0]", "uav1: [-0.9, 0.0]",
       "formations.column.slots.uav1", "uav1: [-0.9", "uav1", "leader 'uav1' cannot take"},
      {"same drone twice", "      uav3: [-0.8, -0.8]", "      uav2: [-0.8, -1.8]",
       "formations.triangle.slots.uav2", "uav2: [-0.8, -1.8]", "uav2", "two slots"},
      {"formation covers every follower", "      uav2: [-0.8, 0.8]\n      uav3: [-0.8, -0.8]\n",
       "      uav2: [-0.8, 0.8]\n", "formations.triangle.slots", "uav2: [-0.8, 0.8]", "uav2",
       "no slot for follower 'uav3'"},
      {"default formation exists", "default_formation: column", "default_formation: colum",
       "default_formation", "colum\n", "colum", "default_formation must name"},
      {"default trajectory exists", "default_trajectory: circle", "default_trajectory: circel",
       "default_trajectory", "circel", "circel", "default_trajectory must name"},
      {"two drones on one IP", "ip: 127.0.0.13", "ip: 127.0.0.12", "drones[2].ip",
       "uav3, ip: 127.0.0.12", "127.0.0.12", "two drones on one IP"},
      {"two drones on one body id", "127.0.0.13, body_id: 3", "127.0.0.13, body_id: 2",
       "drones[2].body_id", "127.0.0.13, body_id: 2", "2", "one rigid-body id"},
      {"two drones on one body name",
       "127.0.0.12, body_id: 2}\n  - {name: uav3, ip: 127.0.0.13, body_id: 3}",
       "127.0.0.12}\n  - {name: uav3, ip: 127.0.0.13, body_name: uav2}", "drones[2].body_name",
       "body_name: uav2", "uav2", "one rigid-body name: 'uav2' is also drones[1] (uav2)"},
      {"duplicate drone name", "{name: uav3,", "{name: uav2,", "drones[2].name",
       "name: uav2, ip: 127.0.0.13", "uav2", "duplicate drone name"},
      {"slots too close to each other", "      uav3: [-0.8, -0.8]", "      uav3: [-0.8, 0.6]",
       "formations.triangle.slots.uav3", "uav3: [-0.8, 0.6]", "uav3",
       "closer than safety.min_separation_m"},
      {"slot too close to the leader", "uav2: [-0.9, 0.0]", "uav2: [-0.3, 0.0]",
       "formations.column.slots.uav2", "uav2: [-0.3", "uav2", "from the leader"},
      {"generated spacing too small", "spacing: 0.9", "spacing: 0.3",
       "formations.wide.generate.spacing", "spacing: 0.3", "0.3", "safety.min_separation_m"},
      {"trajectory inside the geofence", "radius: 1.0", "radius: 3.5", "trajectories.circle",
       "{kind: circle", "{kind: circle", "leaves the geofence"},
      {"slots or generate", "    generate: {shape: v, spacing: 0.9}",
       "    generate: {shape: v, spacing: 0.9}\n    slots: {uav2: [-1, 0], uav3: [-2, 0]}",
       "formations.wide", "generate: {shape: v", "generate",
       "exactly one of 'slots' or 'generate'"},
      {"waypoints kind needs waypoints", ", waypoints: [[1, 1, 1], [1, -1, 1], [-1, -1, 1]]}", "}",
       "trajectories.square.waypoints", "{kind: waypoints", "{kind", "required key 'waypoints'"},
  };
  for (const Rule& rule : rules) check_rule(rule);
}

TEST_CASE("required keys missing are reported at their map") {
  const Rule rules[] = {
      {"kp per axis", "yaw: {kp: 70}", "yaw: {ki: 1}", "control.yaw.kp", "yaw: {ki", "{ki",
       "required key 'kp' is missing"},
      {"drone ip", "{name: uav2, ip: 127.0.0.12, body_id: 2}", "{name: uav2, body_id: 2}",
       "drones[1]", "{name: uav2, body_id: 2}", "{name: uav2", "needs its ip, or its serial"},
      {"leader", "leader: uav1\n", "", "leader", "drones:", "drones:", "required key 'leader'"},
      {"control axis", "  yaw: {kp: 70}\n", "", "control.yaw", "  xy: {kp: 60", "xy",
       "required key 'yaw' is missing"},
  };
  for (const Rule& rule : rules) check_rule(rule);
}

TEST_CASE("mocap bodies bind by name unless an id is given, never by list position") {
  const std::string drones = R"(  - {name: uav1, ip: 127.0.0.11, body_id: 1}
  - {name: uav2, ip: 127.0.0.12, body_id: 2}
  - {name: uav3, ip: 127.0.0.13, body_id: 3}
)";
  const LoadResult r =
      load_config_string(edit(kBase, drones, R"(  - {name: uav1, ip: 127.0.0.11, body_name: Quad1}
  - {name: uav2, ip: 127.0.0.12, body_id: 12}
  - {name: uav3, ip: 127.0.0.13, body_id: 7, body_name: Quad7}
)"));
  INFO(format_errors(r.errors));
  REQUIRE(r.ok());
  const Config& c = *r.config;
  REQUIRE(c.drones.size() == 3);
  CHECK(c.drones[0].body_id == -1);  // the name alone (neither: the drone's name, test_files)
  CHECK(c.drones[0].body_name == "Quad1");
  CHECK(c.drones[1].body_id == 12);  // the id alone
  CHECK(c.drones[1].body_name.empty());
  CHECK(c.drones[2].body_id == 7);  // both (they must agree with the server's definitions)
  CHECK(c.drones[2].body_name == "Quad7");

  // Two drones without ids are no duplicate any more; a defaulted name still collides.
  const LoadResult dup = load_config_string(edit(kBase, drones, R"(  - {name: uav1, ip: 127.0.0.11}
  - {name: uav2, ip: 127.0.0.12, body_name: uav1}
  - {name: uav3, ip: 127.0.0.13}
)"));
  REQUIRE_FALSE(dup.ok());
  const std::string text = format_errors(dup.errors);
  CHECK(text.find("drones[1].body_name") != std::string::npos);
  CHECK(text.find("'uav1' is also drones[0] (uav1)") != std::string::npos);
  CHECK(text.find("body_id") == std::string::npos);
}
