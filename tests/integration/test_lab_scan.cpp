// Drones by serial number (issue 13) against the real skein-sim: `skeinctl lab scan` with skeind
// stopped finds the sim's three drones and their serials; its --yaml output, pasted over the
// config's drones: section, flies (each drone's serial checked at its ip); and `lab scan`
// through the running skeind lists them. Loopback only. The sim reads config/sim.yaml (drones
// at 127.0.0.11..13); only skeind reads the pasted config. A config naming the drones by serial
// alone flies in test_bringup.cpp (after a DHCP move).
#include <catch2/catch.hpp>

#include <chrono>
#include <string>

#include "lab.hpp"
#include "skein/config/loader.hpp"

using namespace std::chrono_literals;
using skein::itest::kBin;
using skein::itest::Lab;
using skein::itest::Process;
using skein::itest::TempDir;
using skein::itest::wait_until;

namespace {

const char* const kSerials[] = {"0TQZKSIM000001", "0TQZKSIM000002", "0TQZKSIM000003"};

/// config/sim.yaml's drones: section replaced by `drones` (its other sections kept).
std::string with_drones(std::string yaml, const std::string& drones) {
  const auto a = yaml.find("\ndrones:\n");
  const auto b = yaml.find("\nleader:", a);
  REQUIRE(a != std::string::npos);
  REQUIRE(b != std::string::npos);
  yaml.replace(a + 1, b - a - 1, drones);
  return yaml;
}

}  // namespace

TEST_CASE("lab scan: finds the sim's drones by serial, and its --yaml output flies") {
  TempDir tmp;
  const std::string sim_yaml = std::string(SKEIN_SOURCE_DIR) + "/config/sim.yaml";
  Process sim({kBin + "/skein-sim", "--config", sim_yaml, "--ground-truth", tmp.path + "/gt.csv"},
              tmp.path + "/sim.out", tmp.path + "/sim.err");
  REQUIRE(sim.wait_output("skein-sim ready", 30s));

  // skeind stopped: an own socket.
  auto [rc, yaml] =
      skein::itest::run(kBin + "/skeinctl lab scan --subnet 127.0.0.0/24 --yaml 2>&1");
  INFO(yaml);
  REQUIRE(rc == 0);
  for (int i = 0; i < 3; ++i) {
    CHECK(yaml.find("ip: 127.0.0.1" + std::to_string(i + 1)) != std::string::npos);
    CHECK(yaml.find(std::string("serial: \"") + kSerials[i] + "\"") != std::string::npos);
  }
  CHECK(yaml.find("own socket") != std::string::npos);  // the path used (stderr)
  // The --yaml output pasted over the drones: section is a valid config (ip + serial).
  const std::string base = skein::itest::slurp(sim_yaml);
  const std::string drones = yaml.substr(yaml.find("# From skeinctl"));
  const auto pasted = skein::config::load_config_string(with_drones(base, drones), "pasted.yaml");
  INFO(skein::config::format_errors(pasted.errors));
  REQUIRE(pasted.ok());
  REQUIRE(pasted.config->drones.size() == 3);
  CHECK(pasted.config->drones[2].ip == "127.0.0.13");
  CHECK(pasted.config->drones[2].serial == kSerials[2]);

  // That pasted config flies: skeind checks each drone's serial at its ip (identity ok).
  Lab lab("natnet", {}, false, false, [&](std::string& y) { y = with_drones(y, drones); });
  INFO("skeind log:\n" << lab.daemon->err());
  const bool linked = wait_until(
      [&] {
        const auto s = lab.status();
        if (!s.contains("drones") || s["drones"].size() != 3) return false;
        for (const auto& d : s["drones"])
          if (d.value("link", "") != "ok" || d.value("identity", "") != "ok") return false;
        return true;
      },
      30s, 250ms);
  INFO(lab.status().dump());
  REQUIRE(linked);
  const auto s = lab.status();
  for (int i = 0; i < 3; ++i) {
    CHECK(s["drones"][i]["ip"] == "127.0.0.1" + std::to_string(i + 1));
    CHECK(s["drones"][i]["serial"] == kSerials[i]);
  }

  // lab scan through the running skeind (it holds the command port).
  REQUIRE(lab.ctl("lab scan --subnet 127.0.0.0/24") == 0);
  CHECK(lab.last_ctl.find("through skeind") != std::string::npos);
  for (const char* sn : kSerials) CHECK(lab.last_ctl.find(sn) != std::string::npos);

  REQUIRE(lab.ctl("start") == 0);
  REQUIRE(lab.wait_state("flying", 60s));
  CHECK(wait_until(
      [&] {
        const auto st = lab.status();
        for (const auto& d : st["drones"])
          if (d.value("flight", "") != "flying") return false;
        return st["drones"].size() == 3;
      },
      20s, 250ms));
  REQUIRE(lab.ctl("stop") == 0);
  REQUIRE(lab.wait_state("idle", 60s));
}
