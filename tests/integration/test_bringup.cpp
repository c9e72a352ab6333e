// Lab bring-up against the real skein-sim (issue 13): `skeinctl lab station` puts a drone that
// sits in access-point mode into station mode; a config naming the drones by serial alone keeps
// flying after a DHCP move (the sim's `dhcp` fault, then a reboot: the drone comes back at
// another address, skeind's discovery finds its serial there); a serial nobody answers refuses
// `start` with the identity check. Loopback addresses only.
#include <catch2/catch.hpp>

#include <chrono>
#include <string>

#include "lab.hpp"

using namespace std::chrono_literals;
using skein::itest::fault;
using skein::itest::kBin;
using skein::itest::Lab;
using skein::itest::wait_until;

namespace {

std::string drone_field(const nlohmann::json& st, const std::string& name, const char* key) {
  for (const auto& d : st.value("drones", nlohmann::json::array()))
    if (d.value("name", "") == name && d.contains(key) && d[key].is_string())
      return d[key].get<std::string>();
  return "";
}

void replace(std::string& y, const std::string& from, const std::string& to) {
  const auto p = y.find(from);
  REQUIRE(p != std::string::npos);
  y.replace(p, from.size(), to);
}

/// The sim's drones as in config/sim.yaml; skeind's named by serial alone, found on 127.0.0.0/24.
void serial_only(std::string& y) {
  for (int i = 1; i <= 3; ++i) {
    const std::string n = std::to_string(i);
    replace(y, "{name: uav" + n + ", ip: 127.0.0.1" + n + ",",
            "{name: uav" + n + ", serial: 0TQZKSIM00000" + n + ",");
  }
  const auto p = y.find("  drone_port: 8889");
  REQUIRE(p != std::string::npos);
  y.insert(y.find('\n', p) + 1, "  discovery: [127.0.0.0/24]\n  discovery_interval_s: 2\n");
}

}  // namespace

TEST_CASE(
    "bring-up: lab station on an access-point drone, a serial config flies after a DHCP move") {
  // uav3 starts in access-point mode at 127.0.1.60, outside the swept /24 (its own Wi-Fi in a real
  // lab).
  Lab lab(
      "natnet", {}, false, true,
      [](std::string& y) {
        const auto p = y.find("\nsim:\n");
        REQUIRE(p != std::string::npos);
        y.insert(p + 6, "  access_point: {uav3: 127.0.1.60}\n");
      },
      serial_only, false);
  INFO("skeind log:\n" << lab.daemon->err());

  // uav3 is on its own access point: not found by serial, so start is refused by identity.
  REQUIRE(wait_until([&] { return drone_field(lab.status(), "uav3", "identity") == "unresolved"; },
                     30s, 250ms));
  CHECK(lab.ctl("start") == 1);
  CHECK(lab.last_ctl.find("identity uav3") != std::string::npos);

  // lab station: the drone reboots onto the "router" (its configured 127.0.0.13).
  auto [rc, out] = skein::itest::run(
      kBin + "/skeinctl lab station --ssid LabNet --password s3cret --drone-ip 127.0.1.60 2>&1");
  INFO(out);
  REQUIRE(rc == 0);
  CHECK(out.find("0TQZKSIM000003") != std::string::npos);
  CHECK(out.find("OK,drone will reboot in 3s") != std::string::npos);
  CHECK(out.find("2.4 GHz") != std::string::npos);
  CHECK(out.find("5 s") != std::string::npos);
  // skeind's periodic re-sweep finds uav3 at its station address.
  const bool found = wait_until(
      [&] {
        const auto st = lab.status();
        return drone_field(st, "uav3", "identity") == "ok" &&
               drone_field(st, "uav3", "ip") == "127.0.0.13" &&
               drone_field(st, "uav3", "link") == "ok";
      },
      40s, 250ms);
  INFO(lab.status().dump());
  REQUIRE(found);

  // DHCP moves uav2 at its next reboot; the serial config follows it.
  REQUIRE(fault("dhcp uav2 127.0.0.42") == "ok");
  REQUIRE(fault("reboot uav2 2") == "ok");
  const bool moved = wait_until(
      [&] {
        const auto st = lab.status();
        return drone_field(st, "uav2", "ip") == "127.0.0.42" &&
               drone_field(st, "uav2", "identity") == "ok" &&
               drone_field(st, "uav2", "link") == "ok";
      },
      40s, 250ms);
  INFO(lab.status().dump());
  REQUIRE(moved);
  REQUIRE(wait_until([&] { return lab.ctl("preflight") == 0; }, 20s, 500ms));
  REQUIRE(lab.ctl("start") == 0);
  REQUIRE(lab.wait_state("flying", 60s));
  REQUIRE(lab.ctl("stop") == 0);
  REQUIRE(lab.wait_state("idle", 60s));
}
