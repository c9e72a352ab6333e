// Staggered takeoff's identity check against the real skein-sim: skeind's config describes a lab
// with two drones swapped (their rigid bodies, or their addresses) relative to the sim's. The
// leader's takeoff raises uav2's body: uav1 lands at once, the flight is refused (landing ->
// landed -> idle, never forming), uav3 never leaves the ground, and `skeinctl status` and the
// flight log's events name the pair.
#include <catch2/catch.hpp>

#include <string>
#include <thread>

#include "lab.hpp"

using namespace std::chrono_literals;
using skein::itest::Lab;
using skein::itest::slurp;
using skein::itest::wait_until;

namespace {

void replace(std::string& yaml, const std::string& from, const std::string& to) {
  const auto p = yaml.find(from);
  REQUIRE(p != std::string::npos);
  yaml.replace(p, from.size(), to);
}

double max_height(const std::vector<skein::itest::GtRow>& rows) {
  double z = 0;
  for (const auto& r : rows) z = std::max(z, r.z);
  return z;
}

}  // namespace

TEST_CASE("takeoff: staggered takeoff catches swapped rigid bodies and swapped addresses") {
  std::function<void(std::string&)> swap;
  std::string rose, stayed;  // the sim's drone that uav1's takeoff reached, and the other
  SECTION("bodies") {
    rose = "uav1", stayed = "uav2";
    swap = [](std::string& y) {
      replace(y, "ip: 127.0.0.11, body_id: 1, body_name: uav1",
              "ip: 127.0.0.11, body_id: 2, body_name: uav2");
      replace(y, "ip: 127.0.0.12, body_id: 2, body_name: uav2",
              "ip: 127.0.0.12, body_id: 1, body_name: uav1");
    };
  }
  SECTION("addresses") {
    rose = "uav2", stayed = "uav1";
    swap = [](std::string& y) {
      replace(y, "{name: uav1, ip: 127.0.0.11,", "{name: uav1, ip: 127.0.0.12,");
      replace(y, "{name: uav2, ip: 127.0.0.12,", "{name: uav2, ip: 127.0.0.11,");
    };
  }
  Lab lab("natnet", {}, false, true, {}, swap);
  REQUIRE(lab.ctl("start") == 0);
  const std::string pair = "uav1's takeoff raised uav2's body";
  REQUIRE(wait_until([&] { return lab.status().value("alert", "").find(pair) == 0; }, 30s));
  const auto st = lab.status();
  CHECK(st.value("state", "") == "landing");
  for (const auto& d : st["drones"])
    if (d.value("name", "") == "uav1") CHECK(d.value("reason", "") == "identity");
  CHECK(lab.ctl("status") == 0);
  CHECK(lab.last_ctl.find("alert: " + pair) != std::string::npos);
  REQUIRE(lab.wait_state("idle", 60s));
  CHECK(wait_until([&] { return lab.all_landed_in_gt(); }, 15s));
  const auto gt = skein::itest::read_gt(lab.gt());
  CHECK(max_height(gt.at(rose)) > 0.3);
  CHECK(max_height(gt.at(stayed)) < 0.05);
  CHECK(max_height(gt.at("uav3")) < 0.05);  // never launched
  const std::string events = slurp(lab.flight_dir() + "/events.csv");
  CHECK(events.find(pair + ": swapped addresses or rigid bodies") != std::string::npos);
  CHECK(events.find("landing identity") != std::string::npos);
  CHECK(events.find("forming") == std::string::npos);
}

// In flight, the mocap swaps two followers' bodies (the sim's `swap` fault: a body swap in the
// mocap software). Each follower is then flown on the other's pose, so its mocap motion
// disagrees with its own telemetry: both hover (reason telemetry_mismatch), latched, and the
// status and the flight log say which quantity disagreed. `stop` still lands them.
TEST_CASE("takeoff: an in-flight body swap makes both drones hover, and status and log say why") {
  using skein::itest::fault;
  Lab lab("natnet");
  REQUIRE(lab.ctl("start") == 0);
  REQUIRE(lab.wait_state("flying", 60s));
  std::this_thread::sleep_for(2s);
  REQUIRE(fault("swap uav2 uav3") == "ok");
  auto mode_reason = [&](const nlohmann::json& st, const std::string& name) {
    for (const auto& d : st["drones"])
      if (d.value("name", "") == name) return d.value("mode", "") + "/" + d.value("reason", "");
    return std::string();
  };
  const std::string hover = "hover/telemetry_mismatch";
  nlohmann::json st;
  const bool both = wait_until(
      [&] {
        st = lab.status();
        return mode_reason(st, "uav2") == hover && mode_reason(st, "uav3") == hover;
      },
      15s);
  INFO(st.dump());
  REQUIRE(both);
  CHECK(mode_reason(st, "uav1") != hover);  // the leader's mocap and telemetry still agree
  CHECK(st.value("alert", "").find("uav") == 0);
  std::this_thread::sleep_for(1s);  // latched: still hovering
  st = lab.status();
  CHECK(mode_reason(st, "uav2") == hover);
  CHECK(mode_reason(st, "uav3") == hover);
  REQUIRE(fault("swap uav2 uav3") == "ok");  // the mocap put right; the operator lands
  REQUIRE(lab.ctl("stop") == 0);
  REQUIRE(lab.wait_state("idle", 60s));
  const std::string events = slurp(lab.flight_dir() + "/events.csv");
  CHECK(events.find(",telemetry,") != std::string::npos);
}
