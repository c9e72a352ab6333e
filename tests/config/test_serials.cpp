// Drones named by serial (issue 13): `serial` beside or instead of `ip`, and tello.discovery.
#include <catch2/catch.hpp>

#include "test_loader_helpers.hpp"

using namespace skein::config;
using namespace skein::config::test;

namespace {

const std::string kSerialDrone = "  - {name: uav2, ip: 127.0.0.12, body_id: 2}";

}  // namespace

TEST_CASE("a drone named by serial alone loads when tello.discovery lists its subnet") {
  std::string text =
      edit(kBase, kSerialDrone, "  - {name: uav2, serial: 0TQZH79ED00W3D, body_id: 2}");
  text = edit(text, "  state_port: 8890\n",
              "  state_port: 8890\n  discovery: [127.0.0.0/24, 127.0.1.0/24]\n");
  const LoadResult r = load_config_string(text, "serial.yaml");
  INFO(format_errors(r.errors));
  REQUIRE(r.ok());
  const Config& c = *r.config;
  CHECK(c.drones[1].ip.empty());
  CHECK(c.drones[1].serial == "0TQZH79ED00W3D");
  CHECK(c.drones[0].serial.empty());
  CHECK(c.tello.discovery == std::vector<std::string>{"127.0.0.0/24", "127.0.1.0/24"});
  CHECK(c.tello.discovery_interval_s == 10.0);  // the default
}

TEST_CASE("tello.discovery_interval_s: read, and out of range named where") {
  const std::string key = "  state_port: 8890\n";
  const LoadResult r =
      load_config_string(edit(kBase, key, key + "  discovery_interval_s: 30\n"), "interval.yaml");
  INFO(format_errors(r.errors));
  REQUIRE(r.ok());
  CHECK(r.config->tello.discovery_interval_s == 30.0);
  const LoadResult bad =
      load_config_string(edit(kBase, key, key + "  discovery_interval_s: 0\n"), "interval.yaml");
  REQUIRE_FALSE(bad.ok());
  const std::string e = format_errors(bad.errors);
  CHECK(e.find("interval.yaml:") != std::string::npos);
  CHECK(e.find("tello.discovery_interval_s") != std::string::npos);
}

TEST_CASE("serial and discovery rules name what is wrong, where") {
  const std::vector<Rule> rules = {
      {"serial without ip and no discovery", kSerialDrone,
       "  - {name: uav2, serial: ABC123, body_id: 2}", "drones[1]",
       kSerialDrone.substr(0, 4) + "{name: uav2, serial", "{", "tello.discovery must list"},
      {"neither ip nor serial", kSerialDrone, "  - {name: uav2, body_id: 2}", "drones[1]",
       "  - {name: uav2, body_id", "{", "needs its ip, or its serial"},
      {"a serial with punctuation", kSerialDrone,
       "  - {name: uav2, ip: 127.0.0.12, serial: 'AB-12', body_id: 2}", "drones[1].serial",
       "serial: 'AB-12'", "'AB-12'", "letters and digits"},
      {"two drones, one serial", kSerialDrone,
       "  - {name: uav2, ip: 127.0.0.12, serial: SN1, body_id: 2}\n"
       "  - {name: uav4, ip: 127.0.0.14, serial: SN1, body_id: 4}",
       "drones[2].serial", "uav4, ip: 127.0.0.14, serial: SN1", "SN1",
       "two drones with one serial"},
      {"discovery not a subnet", "  state_port: 8890\n",
       "  state_port: 8890\n  discovery: [127.0.0.1]\n", "tello.discovery[0]", "[127.0.0.1]",
       "127.0.0.1", "not a subnet"},
      {"discovery with host bits", "  state_port: 8890\n",
       "  state_port: 8890\n  discovery: [127.0.0.5/24]\n", "tello.discovery[0]", "[127.0.0.5/24]",
       "127.0.0.5/24", "did you mean 127.0.0.0/24"},
      {"discovery too large", "  state_port: 8890\n",
       "  state_port: 8890\n  discovery: [10.0.0.0/8]\n", "tello.discovery[0]", "[10.0.0.0/8]",
       "10.0.0.0/8", "too large to sweep"},
      {"discovery listed twice", "  state_port: 8890\n",
       "  state_port: 8890\n  discovery: [127.0.0.0/24, 127.0.0.0/24]\n", "tello.discovery[1]",
       "/24, 127.0.0.0/24]", "127.0.0.0/24]", "listed twice"},
  };
  for (const Rule& rule : rules) check_rule(rule);
}
