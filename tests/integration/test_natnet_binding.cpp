// Bodies bind by name against the real skein-sim streaming ids unlike the list positions
// (sim.natnet.ids: shuffle, drones without body_id), with the real skeind and skeinctl: a body
// renamed away in the sim's definitions (fault `natnet_rename`) refuses `skeinctl start` with the
// reason (preflight's body_bound check); named back, the fleet flies the formation on the right
// poses (ground truth).
#include <catch2/catch.hpp>

#include <string>

#include "lab.hpp"

using namespace std::chrono_literals;
using skein::itest::fault;
using skein::itest::Lab;
using skein::itest::wait_until;

namespace {

// config/sim.yaml with name-only drones and the simulated Motive's ids shuffled.
void shuffled_names(std::string& yaml) {
  for (const char* n : {"uav1", "uav2", "uav3"}) {
    const std::string from = std::string(", body_id: ") + n[3] + ", body_name: " + n + "}";
    const auto p = yaml.find(from);
    REQUIRE(p != std::string::npos);
    yaml.replace(p, from.size(), "}");
  }
  const auto s = yaml.find("\nsim:\n");
  REQUIRE(s != std::string::npos);
  yaml.insert(s + 6, "  natnet: {ids: shuffle}\n");
}

// Drone i's field of `skeinctl status` ("" / -1 while the status is not there).
nlohmann::json drone(Lab& lab, std::size_t i) {
  const auto s = lab.status();
  if (!s.contains("drones") || !s["drones"].is_array() || s["drones"].size() <= i ||
      !s["drones"][i].is_object())
    return nlohmann::json::object();
  return s["drones"][i];
}

}  // namespace

TEST_CASE("natnet binding: shuffled streaming ids fly by name, a missing body refuses start") {
  Lab lab("natnet", {}, false, true, shuffled_names);
  INFO("skeind log:\n" << lab.daemon->err());
  for (const auto& d : lab.cfg.drones) REQUIRE(d.body_id == -1);
  for (std::size_t i = 0; i < 3; ++i)
    CHECK(drone(lab, i).value("mocap_body", "") == "bound by name");

  REQUIRE(fault("natnet_rename uav3 spare") == "ok");
  const bool reported =
      wait_until([&] { return drone(lab, 2).value("mocap_body_problem", "") != ""; }, 15s, 250ms);
  INFO(lab.status().dump());
  REQUIRE(reported);
  CHECK(lab.ctl("start") != 0);
  // Refused by preflight (the loop's own refusal is behind it, core/supervisor.hpp).
  CHECK(lab.last_ctl.find(
            "body_bound uav3: mocap body 'uav3' is not in the server's model definitions") !=
        std::string::npos);
  CHECK(lab.state() == "idle");
  CHECK(lab.daemon->err().find("'uav3' is not in the server's model definitions") !=
        std::string::npos);

  REQUIRE(fault("natnet_rename uav3 uav3") == "ok");
  const bool back = wait_until(
      [&] {
        const auto d = drone(lab, 2);
        return d.value("mocap_body", "") == "bound by name" && d.value("mocap_age_ms", -1.0) >= 0 &&
               d.value("mocap_age_ms", -1.0) < 200;
      },
      15s, 250ms);
  REQUIRE(back);
  REQUIRE(lab.ctl("start") == 0);
  REQUIRE(lab.wait_state("flying", 60s));
  // Formed on the ground truth: each drone flew on its own body's pose.
  double err = 1e9;
  wait_until([&] { return (err = lab.slot_error(lab.cfg.default_formation)) < 0.25; }, 30s, 500ms);
  INFO("slot error: " << err);
  CHECK(err < 0.25);
  REQUIRE(lab.ctl("stop") == 0);
  REQUIRE(lab.wait_state("idle", 60s));
}
