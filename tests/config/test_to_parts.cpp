// The adapters config -> parts' options (config/to_parts.hpp) and the aliased sections: every
// field of a section lands in the part's option of the same meaning.
#include <catch2/catch.hpp>
#include <type_traits>

#include "skein/config/to_parts.hpp"
#include "test_loader_helpers.hpp"

using namespace skein;
using config::test::edit;
using config::test::kBase;

static_assert(std::is_same_v<config::MocapConfig, mocap::SourceOptions>);
static_assert(std::is_same_v<config::MocapProtocol, mocap::Protocol>);
static_assert(std::is_same_v<config::LoopConfig, daemon::LoopOptions>);

namespace {
config::Config load(const std::string& text) {
  const config::LoadResult r = config::load_config_string(text);
  INFO(config::format_errors(r.errors));
  REQUIRE(r.ok());
  return *r.config;
}
}  // namespace

TEST_CASE("to_parts: tello: and safety.link_timeout_s map onto tello::FleetOptions") {
  const std::string text =
      edit(edit(kBase, "  state_port: 8890\n",
                "  state_port: 8891\n  drone_port: 8887\n  command_timeout_s: 0.7\n"
                "  takeoff_timeout_s: 12\n  retries: 5\n  keepalive_s: 4\n"),
           "  min_separation_m: 0.5\n", "  min_separation_m: 0.5\n  link_timeout_s: 2.5\n");
  const config::Config c = load(text);
  const tello::FleetOptions o = config::fleet_options(c);
  CHECK(o.local_ip == "127.0.0.1");
  CHECK(o.command_local_port == 9889);
  CHECK(o.state_port == 8891);
  CHECK(o.drone_port == 8887);
  CHECK(o.command_timeout_s == 0.7);
  CHECK(o.takeoff_timeout_s == 12);
  CHECK(o.retries == 5);
  CHECK(o.keepalive_s == 4);
  CHECK(o.link_timeout_s == 2.5);
  // Defaults agree: an all-default config gives the part's own defaults.
  const tello::FleetOptions d = config::fleet_options(config::Config{});
  const tello::FleetOptions p;
  CHECK(d.local_ip == p.local_ip);
  CHECK(d.command_local_port == p.command_local_port);
  CHECK(d.state_port == p.state_port);
  CHECK(d.drone_port == p.drone_port);
  CHECK(d.command_timeout_s == p.command_timeout_s);
  CHECK(d.takeoff_timeout_s == p.takeoff_timeout_s);
  CHECK(d.retries == p.retries);
  CHECK(d.keepalive_s == p.keepalive_s);
  CHECK(d.link_timeout_s == p.link_timeout_s);
}

TEST_CASE("to_parts: drones: map onto tello::DroneAddress in config order") {
  const config::Config c = load(kBase);
  const auto a = config::drone_addresses(c.drones);
  REQUIRE(a.size() == 3);
  CHECK(a[0].name == "uav1");
  CHECK(a[0].ip == "127.0.0.11");
  CHECK(a[2].name == "uav3");
  CHECK(a[2].ip == "127.0.0.13");
}

TEST_CASE("to_parts: drones: map onto mocap bindings (slot = index, VRPN names id-only drones)") {
  auto drone = [](const char* name, const char* ip, int id, const char* body) {
    config::DroneConfig d;
    d.name = name;
    d.ip = ip;
    d.body_id = id;
    d.body_name = body;
    return d;
  };
  std::vector<config::DroneConfig> ds{drone("uav1", "127.0.0.11", 7, "body7"),
                                      drone("uav2", "127.0.0.12", 9, ""),
                                      drone("uav3", "127.0.0.13", -1, "uav3")};
  const auto n = config::bindings_for(ds, config::MocapProtocol::natnet);
  REQUIRE(n.size() == 3);
  CHECK((n[0].name == "body7" && n[0].id == 7 && n[0].slot == 0));
  CHECK((n[1].name.empty() && n[1].id == 9 && n[1].slot == 1));
  CHECK((n[2].name == "uav3" && n[2].id == -1 && n[2].slot == 2));
  const auto v = config::bindings_for(ds, config::MocapProtocol::vrpn);
  REQUIRE(v.size() == 3);
  CHECK(v[0].name == "body7");
  CHECK((v[1].name == "uav2" && v[1].id == 9));  // id-only: tracked under the drone name
  CHECK(v[2].name == "uav3");
}

TEST_CASE("to_parts: mocap: and loop: are the parts' options (aliases), filled by the reader") {
  const config::Config c = load(edit(edit(kBase, "  rate_hz: 120\n", "  rate_hz: 100\n"),
                                     "loop:\n  rate_hz: 50\n", "loop:\n  rate_hz: 40\n"));
  const mocap::SourceOptions& m = c.mocap;
  CHECK(m.protocol == mocap::Protocol::natnet);
  CHECK(m.server_ip == "127.0.0.2");
  CHECK(m.rate_hz == 100);
  const daemon::LoopOptions& l = c.loop;
  CHECK(l.rate_hz == 40);
}
