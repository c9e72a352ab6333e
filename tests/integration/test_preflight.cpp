// Preflight against the real skein-sim and skeind (core/preflight.hpp, `skeinctl preflight`, the
// checks inside every `start`): a clean lab passes; each fault the sim can produce here refuses
// `skeinctl start` naming its check, and nothing takes off: a low battery, no state stream, a
// body missing from the stream, a drone outside the geofence, two drones too close, a Y-up
// stream. Swapped bodies on the ground look like a clean lab to every check (both bodies sit
// level on the floor); staggered takeoff catches them (test_takeoff.cpp). Nothing flies in
// this file: every start is refused (each TEST_CASE is one lab start-up, ~10-20 s).
#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include <set>
#include <string>

#include "lab.hpp"

using namespace std::chrono_literals;
using skein::itest::fault;
using skein::itest::Lab;
using skein::itest::wait_until;

namespace {

/// `skeinctl --json preflight`: its exit code and the "preflight" object ({} if none).
struct Preflight {
  int rc = -1;
  nlohmann::json j = nlohmann::json::object();
  /// "name drone" of every failed check.
  std::set<std::string> failed() const {
    std::set<std::string> out;
    for (const auto& c : j.value("checks", nlohmann::json::array()))
      if (!c.value("pass", true)) {
        const std::string d = c.value("drone", "");
        out.insert(c.value("name", "?") + (d.empty() ? "" : " " + d));
      }
    return out;
  }
};

Preflight preflight(Lab& lab) {
  Preflight p;
  p.rc = lab.ctl("preflight --json");
  const auto r = nlohmann::json::parse(lab.last_ctl, nullptr, false);
  if (r.is_object() && r.contains("preflight") && r["preflight"].is_object()) p.j = r["preflight"];
  return p;
}

/// Start is refused by preflight, naming `check` (its failure text) in the error, with the table
/// of failed checks, and the fleet stays on the ground.
void start_refused_with(Lab& lab, const std::string& check) {
  CHECK(lab.ctl("start") == 1);
  CHECK(lab.last_ctl.find("skeinctl: refused: preflight failed: ") != std::string::npos);
  CHECK(lab.last_ctl.find(check) != std::string::npos);
  CHECK(lab.last_ctl.find("FAIL") != std::string::npos);  // the failed checks' table
  CHECK(lab.state() == "idle");
  CHECK_FALSE(lab.any_airborne_in_gt());
}

}  // namespace

TEST_CASE("preflight: a clean lab passes, a low battery and a lost state stream refuse start") {
  Lab lab("natnet");
  INFO("skeind log:\n" << lab.daemon->err());

  // Right after the lab came up: every check of every drone passes (settled, not retried here).
  Preflight p = preflight(lab);
  INFO(lab.last_ctl);
  CHECK(p.rc == 0);
  CHECK(p.j.value("pass", false));
  CHECK(p.failed().empty());
  std::set<std::string> names;
  for (const auto& c : p.j.value("checks", nlohmann::json::array()))
    names.insert(c.value("name", ""));
  for (const char* n : {"link", "sdk_mode", "state_stream", "battery", "tello_on_ground",
                        "identity", "body_bound", "body_fresh", "mocap_rate", "mocap_latency",
                        "on_floor", "level", "in_geofence", "separation", "up_axis"})
    CHECK(names.count(n) == 1);
  // The table: one line per check and the verdict.
  CHECK(lab.ctl("preflight") == 0);
  CHECK(lab.last_ctl.find("preflight: pass (0 of 43 checks failed)") != std::string::npos);

  // A low battery (floor 15 % + margin 5 %).
  REQUIRE(fault("battery uav2 12") == "ok");
  REQUIRE(
      wait_until([&] { return preflight(lab).failed().count("battery uav2") == 1; }, 15s, 250ms));
  CHECK(preflight(lab).failed() == std::set<std::string>{"battery uav2"});
  start_refused_with(lab, "battery uav2: 12 % < 20 % (charge or swap the battery)");
  REQUIRE(fault("battery uav2 90") == "ok");
  REQUIRE(wait_until([&] { return preflight(lab).rc == 0; }, 15s, 250ms));

  // uav2's state datagrams stop reaching the host (its replies still do).
  REQUIRE(fault("loss uav2 state 1") == "ok");
  REQUIRE(wait_until([&] { return preflight(lab).failed().count("state_stream uav2") == 1; }, 15s,
                     250ms));
  start_refused_with(lab, "state_stream uav2");
  REQUIRE(fault("loss uav2 state 0") == "ok");
  const bool back = wait_until([&] { return preflight(lab).rc == 0; }, 20s, 250ms);
  INFO(lab.last_ctl);
  CHECK(back);

  // uav3's body missing from the stream altogether (the sim's `hide`).
  REQUIRE(fault("hide uav3") == "ok");
  REQUIRE(wait_until([&] { return preflight(lab).failed().count("body_fresh uav3") == 1; }, 15s,
                     250ms));
  start_refused_with(lab, "body_fresh uav3");
  REQUIRE(fault("show uav3") == "ok");
  REQUIRE(wait_until([&] { return preflight(lab).rc == 0; }, 15s, 250ms));

  // uav3 set down outside the geofence (x 5 m; the fence is +-3 m), then 0.3 m from uav2 (the
  // sim's start grid: uav2 at y 0, uav3 at y -1; min separation 0.5 m).
  REQUIRE(fault("place uav3 5 -1 0") == "ok");
  REQUIRE(wait_until([&] { return preflight(lab).failed().count("in_geofence uav3") == 1; }, 15s,
                     250ms));
  start_refused_with(lab, "in_geofence uav3");
  REQUIRE(fault("place uav3 0 -0.3 0") == "ok");
  REQUIRE(wait_until([&] { return preflight(lab).failed().count("separation uav3") == 1; }, 15s,
                     250ms));
  start_refused_with(lab, "separation uav3");
  REQUIRE(fault("place uav3 0 -1 0") == "ok");
  const bool clean = wait_until([&] { return preflight(lab).rc == 0; }, 15s, 250ms);
  INFO(lab.last_ctl);
  CHECK(clean);
}

TEST_CASE("preflight: a Y-up mocap stream read as Z-up refuses start with up_axis") {
  // The sim's mocap emits Y-up (sim.up_axis) while skeind reads mocap.up_axis: z.
  Lab lab("natnet", {}, false, true, [](std::string& yaml) {
    const std::string from = "\n  up_axis: z                  # z | y: the world convention";
    const auto at = yaml.find(from);
    REQUIRE(at != std::string::npos);
    yaml.replace(at, from.size(), "\n  up_axis: y                  # z | y: the world convention");
  });
  INFO("skeind log:\n" << lab.daemon->err());
  REQUIRE(lab.cfg.mocap.up_axis == skein::core::UpAxis::Z);
  const Preflight p = preflight(lab);
  INFO(lab.last_ctl);
  CHECK(p.rc == 1);
  CHECK(p.failed().count("up_axis") == 1);
  CHECK(lab.last_ctl.find("set mocap.up_axis: Y") != std::string::npos);
  start_refused_with(lab, "up_axis: ");
  CHECK(lab.last_ctl.find("set mocap.up_axis: Y") != std::string::npos);
}
