// The shipped files load cleanly; files that cannot be read are errors; defaults are filled.
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>

#include "test_loader_helpers.hpp"

using namespace skein::config;
using namespace skein::config::test;

namespace {

std::string config_path(const char* name) {
  return std::string(SKEIN_SOURCE_DIR) + "/config/" + name;
}

// A scratch file removed at scope exit (under the build's temp dir: no fixed shared path).
struct TempFile {
  std::filesystem::path path;
  explicit TempFile(const std::string& text) {
    path = std::filesystem::temp_directory_path() /
           ("skein-config-test-" + std::to_string(::getpid()) + "-" +
            std::to_string(reinterpret_cast<std::uintptr_t>(this)) + ".yaml");
    std::ofstream(path) << text;
  }
  ~TempFile() { std::filesystem::remove(path); }
};

}  // namespace

TEST_CASE("config/skein.yaml (the paper's lab) loads with zero errors") {
  const LoadResult r = load_config_file(config_path("skein.yaml"));
  INFO(format_errors(r.errors));
  REQUIRE(r.ok());
  const Config& c = *r.config;
  CHECK(c.source_file == config_path("skein.yaml"));
  REQUIRE(c.drones.size() == 3);
  CHECK(c.mocap.protocol == MocapProtocol::vrpn);
  CHECK(c.mocap.server_ip == "10.1.1.198");
  CHECK(c.mocap.up_axis == skein::core::UpAxis::Z);
  CHECK(c.drone_index(c.leader) >= 0);
  for (const auto& d : c.drones) CHECK(d.body_name == d.name);
  CHECK(c.loop.rate_hz == 50);
  CHECK(c.control.xy.anti_windup == skein::core::AntiWindup::multi_type);
  // Fig. 14b's column: the second follower straight behind the first.
  const FormationSpec* column = nullptr;
  for (const auto& f : c.formations)
    if (f.name == "column") column = &f;
  REQUIRE(column != nullptr);
  REQUIRE(column->slots.size() == 2);
  CHECK(column->slots[1].lx < column->slots[0].lx);
  CHECK(column->slots[1].ly == column->slots[0].ly);
  bool circle = false;
  for (const auto& t : c.trajectories)
    circle = circle || (t.kind == skein::core::TrajectoryKind::circle && t.speed == 0.5);
  CHECK(circle);
  CHECK(c.control_socket.path == "/run/skein/skeind.sock");
  CHECK(c.control_socket.group == "skein");
  CHECK(c.flight_log.directory == "/var/lib/skein/flights");
}

TEST_CASE("config/sim.yaml (the simulated lab) loads with zero errors") {
  const std::string path = config_path("sim.yaml");
  if (!std::filesystem::exists(path)) {
    WARN("config/sim.yaml does not exist yet: skipped");
    return;
  }
  const LoadResult r = load_config_file(path);
  INFO(format_errors(r.errors));
#if !SKEIN_WITH_DDS
  // A build without Cyclone DDS refuses its `dds:` section, and only that.
  REQUIRE(r.errors.size() == 1);
  CHECK(r.errors[0].path == "dds");
  CHECK(r.errors[0].message.find("built without DDS") != std::string::npos);
  return;
#endif
  REQUIRE(r.ok());
  CHECK(r.config->dds.enabled);
  CHECK(r.config->dds.interface == "lo");  // the simulated lab's DDS stays on loopback
  // Its `sim:` section is skein-sim's (tests/sim: load_sim_config reads it from the file).
  for (const auto& d : r.config->drones) CHECK(d.ip.rfind("127.", 0) == 0);  // loopback lab
}

TEST_CASE("a missing file is one error without a position") {
  const std::string path = "/nonexistent-skein-dir/skein.yaml";
  const LoadResult r = load_config_file(path);
  REQUIRE_FALSE(r.ok());
  REQUIRE(r.errors.size() == 1);
  CHECK(r.errors[0].file == path);
  CHECK(r.errors[0].line == 0);
  CHECK(r.errors[0].message.find("cannot open") != std::string::npos);
  CHECK(format_errors(r.errors) == path + ": " + r.errors[0].message + "\n");
}

TEST_CASE("a directory or an empty file is an error, not a crash") {
  const LoadResult dir = load_config_file(std::filesystem::temp_directory_path().string());
  CHECK_FALSE(dir.ok());
  CHECK_FALSE(dir.errors.empty());
  TempFile empty("");
  const LoadResult e = load_config_file(empty.path.string());
  REQUIRE_FALSE(e.ok());
  REQUIRE(e.errors.size() == 1);
  CHECK(e.errors[0].message.find("empty") != std::string::npos);
}

TEST_CASE("errors from a file carry its name and format as file:line:col: path: message") {
  const std::string text = edit(kBase, "  rate_hz: 50", "  rate_hz: -5");
  TempFile f(text);
  const LoadResult r = load_config_file(f.path.string());
  REQUIRE(r.errors.size() == 1);
  const Position p = position_of(text, "rate_hz: -5", "-5");
  const ConfigError& e = r.errors[0];
  CHECK(e.file == f.path.string());
  CHECK(e.line == p.line);
  CHECK(e.column == p.column);
  CHECK(format_errors(r.errors) == f.path.string() + ":" + std::to_string(p.line) + ":" +
                                       std::to_string(p.column) + ": loop.rate_hz: " + e.message +
                                       "\n");
}

TEST_CASE("defaults are filled when optional keys are absent") {
  const std::string minimal = R"(drones:
  - {name: solo, ip: 127.0.0.11}
leader: solo
control:
  xy: {kp: 1}
  z: {kp: 2}
  yaw: {kp: 3}
)";
  const LoadResult r = load_config_string(minimal);
  INFO(format_errors(r.errors));
  REQUIRE(r.ok());
  const Config& c = *r.config;
  CHECK(c.source_file == "<string>");
  REQUIRE(c.drones.size() == 1);
  CHECK(c.drones[0].body_id == -1);        // not configured: never the position in the list
  CHECK(c.drones[0].body_name == "solo");  // the drone's name
  const MocapConfig m;
  CHECK(c.mocap.protocol == m.protocol);
  CHECK(c.mocap.server_ip == m.server_ip);
  CHECK(c.mocap.rate_hz == m.rate_hz);
  CHECK(c.mocap.data_port == m.data_port);
  const TelloConfig t;
  CHECK(c.tello.command_local_port == t.command_local_port);
  CHECK(c.tello.state_port == t.state_port);
  CHECK(c.tello.keepalive_s == t.keepalive_s);
  CHECK(c.loop.rate_hz == LoopConfig{}.rate_hz);
  const skein::core::PidGains g;
  CHECK(c.control.yaw.kp == 3);
  CHECK(c.control.yaw.nu == g.nu);
  CHECK(c.control.yaw.u_max == g.u_max);
  CHECK(c.control.yaw.anti_windup == g.anti_windup);
  CHECK(c.control.takeoff_altitude_m == ControlConfig{}.takeoff_altitude_m);
  const SafetyConfig s;
  CHECK(c.safety.min_separation_m == s.min_separation_m);
  CHECK(c.safety.geofence_max == s.geofence_max);
  CHECK(c.safety.max_tilt_rad == s.max_tilt_rad);
  CHECK(c.control_socket.path == ControlSocketConfig{}.path);
  CHECK(c.flight_log.directory == FlightLogConfig{}.directory);
  CHECK(c.formations.empty());  // no followers: none needed
  CHECK(c.default_formation.empty());
  // No trajectories: one hover at the takeoff altitude, the default.
  REQUIRE(c.trajectories.size() == 1);
  CHECK(c.trajectories[0].kind == skein::core::TrajectoryKind::hover);
  CHECK(c.trajectories[0].center.z() == c.control.takeoff_altitude_m);
  CHECK(c.default_trajectory == c.trajectories[0].name);
}

TEST_CASE("default formation and trajectory are the first ones when not named") {
  std::string text = edit(kBase, "default_formation: column\n", "");
  text = edit(text, "default_trajectory: circle\n", "");
  const LoadResult r = load_config_string(text);
  INFO(format_errors(r.errors));
  REQUIRE(r.ok());
  CHECK(r.config->default_formation == r.config->formations.front().name);
  CHECK(r.config->default_trajectory == r.config->trajectories.front().name);
}

TEST_CASE("followers without any formation is an error") {
  const std::string text =
      edit(kBase,
           kBase.substr(kBase.find("formations:"),
                        kBase.find("trajectories:") - kBase.find("formations:")),
           "");
  const std::string no_default = edit(text, "default_formation: column\n", "");
  const LoadResult r = load_config_string(no_default);
  REQUIRE(errors_at(r, "formations").size() == 1);
  CHECK(errors_at(r, "formations")[0].message.find("at least one formation") != std::string::npos);
}

TEST_CASE("the sim section is a known key, left to skein-sim") {
  // Accepted whatever it holds (skein-sim validates it: tests/sim "load_sim_config reads ...").
  const LoadResult r = load_config_string(kBase + "sim:\n  physics_hz: 400\n  anything: [1, 2]\n");
  INFO(format_errors(r.errors));
  REQUIRE(r.ok());
}
