// The operating surface against a running daemon: every skeinctl command, accepted and refused,
// a reload accepted and one rejected mid-flight, emergency, and the flight log's contents after
// the flight. Real skein-sim + skeind + skeinctl on loopback (the lab of config/sim.yaml); bounded
// waits only, nothing timed.
#include <catch2/catch.hpp>

#include <filesystem>
#include <regex>

#include "lab.hpp"

using namespace std::chrono_literals;
using skein::itest::Lab;
using skein::itest::slurp;
using skein::itest::wait_until;

namespace {

std::string drone_flight(Lab& lab, const std::string& name) {
  const nlohmann::json s = lab.status();  // keep it alive across the loop
  if (!s.contains("drones")) return "";
  for (const auto& d : s["drones"])
    if (d.value("name", "") == name) return d.value("flight", "");
  return "";
}

}  // namespace

TEST_CASE("operate: every skeinctl command against a running daemon, accepted and refused") {
  Lab lab("natnet");
  INFO("skeind log:\n" << lab.daemon->err());

  // ---- refused while landed: nothing moves
  CHECK(lab.ctl("formation column") == 1);
  CHECK(lab.last_ctl.find("only while flying") != std::string::npos);
  CHECK(lab.ctl("hold") == 1);
  CHECK(lab.ctl("land") == 1);
  CHECK(lab.last_ctl.find("nothing is flying") != std::string::npos);
  CHECK(lab.ctl("land uav2") == 1);
  CHECK(lab.ctl("trajectory circle") == 1);
  CHECK(lab.ctl("emergency") == 2);  // usage: needs --yes
  CHECK(lab.ctl("start --formation nosuch") == 1);
  CHECK(lab.ctl("frobnicate") == 2);
  CHECK(lab.state() == "idle");
  CHECK_FALSE(lab.any_airborne_in_gt());

  // ---- a mission
  REQUIRE(lab.ctl("start --formation triangle --trajectory hover") == 0);
  REQUIRE(lab.wait_state("flying", 60s));
  CHECK(lab.ctl("start") == 1);  // a second start
  CHECK(lab.ctl("trajectory nosuch") == 1);
  CHECK(lab.ctl("formation nosuch") == 1);
  CHECK(lab.state() == "flying");

  CHECK(lab.ctl("trajectory circle") == 0);
  CHECK(wait_until([&] { return lab.status().value("trajectory", "") == "circle"; }, 10s));
  REQUIRE(lab.wait_state("flying", 30s));

  CHECK(lab.ctl("hold") == 0);
  CHECK(lab.wait_state("holding", 10s));
  CHECK(lab.ctl("trajectory hover") == 0);  // resumes from the hold
  REQUIRE(lab.wait_state("flying", 30s));

  // ---- reload mid-flight: a valid change accepted, an invalid file refused, flight undisturbed
  const std::string good = slurp(lab.cfg_path);
  std::string tuned = good;
  const auto kp = tuned.find("xy:  {kp: 120");
  REQUIRE(kp != std::string::npos);
  tuned.replace(kp, 13, "xy:  {kp: 110");
  std::ofstream(lab.cfg_path) << tuned;
  CHECK(lab.ctl("reload") == 0);
  std::ofstream(lab.cfg_path) << good << "\nloop: {rate_hz: -5}\n";  // a duplicate, bad section
  CHECK(lab.ctl("reload") == 1);
  CHECK(std::regex_search(lab.last_ctl, std::regex(R"(sim\.yaml:\d+:\d+)")));  // file:line:col
  std::ofstream(lab.cfg_path) << good;
  CHECK(lab.state() == "flying");

  // ---- land one drone: the others keep flying
  CHECK(lab.ctl("land uav3") == 0);
  CHECK(wait_until([&] { return drone_flight(lab, "uav3") == "landed"; }, 20s));
  CHECK(lab.ctl("land uav3") == 1);  // not flying any more
  CHECK(lab.state() == "flying");
  CHECK(drone_flight(lab, "uav2") == "flying");

  CHECK(lab.ctl("stop") == 0);
  REQUIRE(lab.wait_state("idle", 60s));
  CHECK(wait_until([&] { return lab.all_landed_in_gt(); }, 15s));

  // ---- the flight log of that flight
  const std::string fd = lab.flight_dir();
  REQUIRE_FALSE(fd.empty());
  const std::string ticks = slurp(fd + "/ticks.csv");
  const std::string events = slurp(fd + "/events.csv");
  const std::string timing = slurp(fd + "/timing.csv");
  CHECK(ticks.rfind("time,tick,drone,fleet_state,drone_mode,mocap_valid,x,y,z,yaw,", 0) == 0);
  for (const char* d : {",uav1,", ",uav2,", ",uav3,"}) CHECK(ticks.find(d) != std::string::npos);
  CHECK(ticks.find(",flying,") != std::string::npos);
  CHECK(ticks.find(",holding,") != std::string::npos);
  CHECK(events.find("taking_off") != std::string::npos);
  CHECK(events.find("hold") != std::string::npos);
  CHECK(events.find("reload") != std::string::npos);
  CHECK(events.find("uav3") != std::string::npos);
  CHECK(std::count(timing.begin(), timing.end(), '\n') > 100);  // a row per tick
  CHECK(slurp(fd + "/flight.json").find("\"t0_monotonic_s\"") != std::string::npos);
}

TEST_CASE("operate: emergency --yes stops every motor mid-flight") {
  Lab lab("natnet");
  REQUIRE(lab.ctl("start") == 0);
  REQUIRE(lab.wait_state("flying", 60s));
  REQUIRE(wait_until([&] { return lab.any_airborne_in_gt(); }, 10s));
  CHECK(lab.ctl("emergency --yes") == 0);
  CHECK(lab.wait_state("emergency", 10s));
  // motors off: every drone falls to the ground in the sim's ground truth
  CHECK(wait_until([&] { return !lab.any_airborne_in_gt(); }, 10s));
  CHECK(lab.ctl("start") == 1);  // nothing restarts out of an emergency by itself
}
