// Identification, then flight, on the spread sim: every simulated drone has its own true
// dynamics (sim.dynamics.spread), `skeinctl identify` flies rc steps on one follower's axes and
// fits them, the fit is checked against the sim's truth file, `skeinctl reload` flies with the
// calibration, and the formation still holds its slots and lands. Real skein-sim + skeind +
// skeinctl on loopback; bounded waits only, nothing timed.
#include <catch2/catch.hpp>

#include <cmath>
#include <thread>

#include "lab.hpp"

using namespace std::chrono_literals;
using skein::itest::Lab;
using skein::itest::slurp;
using skein::itest::TempDir;
using skein::itest::wait_until;

namespace {
void replace_once(std::string& s, const std::string& from, const std::string& to) {
  const auto p = s.find(from);
  REQUIRE(p != std::string::npos);
  s.replace(p, from.size(), to);
}
}  // namespace

TEST_CASE("identify: a follower's x and yaw on the spread sim, within 10 % / 15 ms of the truth") {
  TempDir files;
  const std::string cal = files / "calibration.yaml", truth = files / "truth.json";
  Lab lab("natnet", {}, false, true, [&](std::string& yaml) {
    replace_once(yaml, "  calibration: /tmp/skein-sim/calibration.yaml", "  calibration: " + cal);
    replace_once(yaml, "  truth_file: \"\"", "  truth_file: " + truth);
    replace_once(yaml, "  dynamics:\n", "  dynamics:\n    spread: {seed: 2}\n");
  });
  INFO("skeind log:\n" << lab.daemon->err());
  CHECK(lab.daemon->err().find("not found: every drone flies control.model") != std::string::npos);

  CHECK(lab.ctl("identify uav2") == 1);  // refused while idle: nothing flies
  CHECK(lab.last_ctl.find("must be flying") != std::string::npos);
  REQUIRE(lab.ctl("start --formation triangle --trajectory hover") == 0);
  REQUIRE(lab.wait_state("flying", 60s));
  CHECK(lab.ctl("identify nosuch") == 1);
  CHECK(lab.ctl("identify uav2 --axes x,w") == 1);
  CHECK(lab.last_ctl.find("no axis 'w'") != std::string::npos);

  REQUIRE(lab.ctl("identify uav2 --axes x,yaw --timeout 120") == 0);
  CHECK(lab.last_ctl.find("written: " + cal) != std::string::npos);
  const auto fits = nlohmann::json::parse(slurp(cal + ".json"));
  const auto tru = nlohmann::json::parse(slurp(truth));
  nlohmann::json t2;
  for (const auto& d : tru["drones"])
    if (d["name"] == "uav2") t2 = d;
  REQUIRE(fits["fits"].size() == 2);
  for (const auto& f : fits["fits"]) {
    const std::string axis = f["axis"];
    INFO("axis " << axis << " fit " << f.dump() << " truth " << t2[axis].dump());
    REQUIRE(f["ok"] == true);
    CHECK(f["samples"].size() > 200);  // [t_cmd, u, t_meas, p] rows
    const double k = 0.5 * (f["k"].get<double>() + f["k_neg"].get<double>());
    CHECK(std::abs(k / t2[axis]["k"].get<double>() - 1.0) < 0.10);
    CHECK(std::abs(f["tau_s"].get<double>() / t2[axis]["tau_s"].get<double>() - 1.0) < 0.10);
    CHECK(std::abs(f["delay_s"].get<double>() - t2[axis]["delay_s"].get<double>()) < 0.015);
  }

  // Flown with the calibration: the reload reads it (uav2 calibrated), the formation holds.
  REQUIRE(lab.ctl("reload") == 0);
  CHECK(wait_until(
      [&] { return lab.daemon->err().find("1 of 3 drones from") != std::string::npos; }, 10s));
  REQUIRE(lab.ctl("trajectory circle") == 0);
  REQUIRE(lab.wait_state("flying", 30s));
  std::this_thread::sleep_for(8s);
  CHECK(lab.slot_error("triangle") < 0.10);
  REQUIRE(lab.ctl("stop") == 0);
  CHECK(wait_until([&] { return lab.all_landed_in_gt(); }, 60s, 500ms));
  CHECK(lab.min_separation() > 0.5);
}
