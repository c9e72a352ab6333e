// One simulated Tello on a fake clock for the sim's unit tests: a one-body World and its
// TelloDrone, commands at a chosen spacing, the physics run in 5 ms steps, deferred replies
// collected with their time. Shared by the ideal (test_tello_drone) and realistic
// (test_tello_firmware) firmware tests.
#pragma once

#include <catch2/catch.hpp>

#include <cmath>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "skein/sim/tello_drone.hpp"
#include "skein/sim/world.hpp"

namespace skein::sim::test {

constexpr double kDt = 0.005;

struct DroneRig {
  /// `spacing_s`: the clock jumps this far before each command, the physics not stepped (0:
  /// commands at the same instant).
  DroneRig(TelloParams p, Dynamics d, double spacing_s)
      : world(1, d), drone(world, 0, std::move(p)), spacing(spacing_s) {}
  World world;
  TelloDrone drone;
  double spacing = 0.0;
  double t = 0;
  std::vector<std::pair<double, std::string>> deferred;  // (time, reply)

  std::optional<std::string> send(const std::string& c) {
    t += spacing;
    return drone.handle(c, t);
  }
  void run(double seconds) {
    const int n = static_cast<int>(std::lround(seconds / kDt));
    for (int k = 0; k < n; ++k) {
      t += kDt;
      world.step(kDt, t);
      if (auto r = drone.update(t, kDt)) deferred.emplace_back(t, *r);
    }
  }
  /// Runs until a deferred reply arrives (at most `limit` s); returns it or "".
  std::string wait_reply(double limit = 20.0) {
    deferred.clear();
    for (double s = 0; s < limit && deferred.empty(); s += 0.05) run(0.05);
    return deferred.empty() ? "" : deferred.front().second;
  }
  /// `command`, `takeoff`, its deferred `ok`; returns the takeoff's reply time (s).
  double take_off() {
    REQUIRE(send("command") == std::optional<std::string>("ok"));
    REQUIRE_FALSE(send("takeoff").has_value());
    const double t0 = t;
    REQUIRE(wait_reply() == "ok");
    return deferred.front().first - t0;
  }
};

}  // namespace skein::sim::test
