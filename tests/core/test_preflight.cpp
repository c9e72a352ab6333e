// Tests of core/preflight: a clean lab passes every check; each fault fails its own check (and,
// where the fault cannot help it, only the checks named with it).
#include <catch2/catch.hpp>

#include <cmath>
#include <functional>
#include <set>
#include <string>
#include <vector>

#include "skein/core/preflight.hpp"

using namespace skein::core;

namespace {

// The drones' yaws: turned ones show a Y-up stream read as Z-up as a tilt of their yaw.
constexpr double kYaw[3] = {0.0, 0.1, 0.6};

/// Three drones on the floor 1 m apart (as skein-sim places them), everything healthy.
std::vector<PreflightDrone> clean_lab() {
  std::vector<PreflightDrone> v(3);
  for (int i = 0; i < 3; ++i) {
    PreflightDrone& d = v[static_cast<std::size_t>(i)];
    d.name = "uav" + std::to_string(i + 1);
    d.link = LinkState::ok;
    d.sdk_mode = true;
    d.has_state = true;
    d.state_hz = 10;
    d.state_stream_s = 30;
    d.state_age_s = 0.05;
    d.battery_pct = 87;
    d.tof_cm = 10;
    d.h_cm = 0;
    d.bound = true;
    d.has_sample = true;
    d.tracking_valid = true;
    d.sample_age_s = 0.008;
    d.position = Vec3(0, 1.0 - i, 0.002);
    d.orientation = quat_from_yaw(kYaw[i]);
    d.mocap_rate_hz = 119;
    d.mocap_latency_ms = 4;
    d.mocap_samples = 5000;
  }
  return v;
}

PreflightLimits sim_limits() {
  PreflightLimits l;
  l.geofence_min = Vec3(-4.5, -4.5, 0);
  l.geofence_max = Vec3(4.5, 4.5, 2.5);
  l.min_separation_m = 0.5;
  l.battery_floor_pct = 15;
  l.mocap_rate_hz = 120;
  return l;
}

std::vector<PreflightCheck> run(const std::vector<PreflightDrone>& d,
                                const PreflightLimits& l = sim_limits()) {
  return run_preflight(d, PreflightParams{}, l);
}

/// "name drone" of every failing check.
std::set<std::string> failing(const std::vector<PreflightCheck>& checks) {
  std::set<std::string> out;
  for (const auto& c : checks)
    if (!c.pass) out.insert(c.drone.empty() ? c.name : c.name + " " + c.drone);
  return out;
}

const PreflightCheck& find(const std::vector<PreflightCheck>& checks, const std::string& name,
                           const std::string& drone) {
  for (const auto& c : checks)
    if (c.name == name && c.drone == drone) return c;
  FAIL("no check " << name << " " << drone);
  return checks.front();
}

/// The lab as seen through a mocap stream of up axis `streamed` read as `read`.
void restream(std::vector<PreflightDrone>& lab, UpAxis streamed, UpAxis read) {
  for (auto& d : lab) {
    Pose truth;
    truth.position = d.position;
    truth.orientation = d.orientation;
    Vec3 raw_p;
    Quat raw_q;
    pose_to_mocap(truth, streamed, raw_p, raw_q);
    const Pose seen = pose_from_mocap(raw_p, raw_q, read);
    d.position = seen.position;
    d.orientation = seen.orientation;
  }
}

}  // namespace

TEST_CASE("preflight: a clean lab passes every check, each named once per drone", "[preflight]") {
  const auto checks = run(clean_lab());
  INFO(preflight_failures(checks));
  CHECK(preflight_pass(checks));
  CHECK_FALSE(preflight_settling(checks));
  CHECK(preflight_failures(checks).empty());
  const std::vector<std::string> per_drone = {
      "link",     "sdk_mode",   "state_stream", "battery",    "tello_on_ground",
      "identity", "body_bound", "body_fresh",   "mocap_rate", "mocap_latency",
      "on_floor", "level",      "in_geofence",  "separation"};
  for (const std::string d : {"uav1", "uav2", "uav3"})
    for (const auto& name : per_drone) {
      const auto& c = find(checks, name, d);
      CHECK(c.pass);
      CHECK_FALSE(c.measured.empty());
      CHECK(c.advice.empty());  // advice only for failures
    }
  CHECK(find(checks, "up_axis", "").pass);
  CHECK(checks.size() == per_drone.size() * 3 + 1);
}

TEST_CASE("preflight: each fault fails its own check and no other", "[preflight]") {
  struct Fault {
    const char* what;
    std::function<void(std::vector<PreflightDrone>&)> apply;
    std::set<std::string> fails;
  };
  const std::vector<Fault> faults = {
      {"link lost", [](auto& v) { v[1].link = LinkState::lost; }, {"link uav2"}},
      {"not in SDK mode", [](auto& v) { v[1].sdk_mode = false; }, {"sdk_mode uav2"}},
      {"state at 2 Hz", [](auto& v) { v[1].state_hz = 2; }, {"state_stream uav2"}},
      {"state stopped 3 s ago", [](auto& v) { v[1].state_age_s = 3; }, {"state_stream uav2"}},
      {"battery 12 %", [](auto& v) { v[1].battery_pct = 12; }, {"battery uav2"}},
      {"battery 19 % (floor 15 + margin 5)",
       [](auto& v) { v[2].battery_pct = 19; },
       {"battery uav3"}},
      {"Tello says airborne (h)", [](auto& v) { v[0].h_cm = 80; }, {"tello_on_ground uav1"}},
      {"Tello says airborne (tof)", [](auto& v) { v[0].tof_cm = 95; }, {"tello_on_ground uav1"}},
      {"identity problem",
       [](auto& v) { v[2].identity_problem = "serial 0TQZ2 at 127.0.0.13, configured 0TQZ3"; },
       {"identity uav3"}},
      {"body not bound",
       [](auto& v) {
         v[1].bound = false;
         v[1].binding_problem = "mocap body 'uav2' is not in the server's model definitions";
       },
       {"body_bound uav2"}},
      {"stale sample", [](auto& v) { v[1].sample_age_s = 0.5; }, {"body_fresh uav2"}},
      {"mocap 30 Hz of 120", [](auto& v) { v[1].mocap_rate_hz = 30; }, {"mocap_rate uav2"}},
      {"mocap latency 80 ms", [](auto& v) { v[1].mocap_latency_ms = 80; }, {"mocap_latency uav2"}},
      {"on a table", [](auto& v) { v[1].position.z() = 0.6; }, {"on_floor uav2"}},
      {"below the floor", [](auto& v) { v[1].position.z() = -0.3; }, {"on_floor uav2"}},
      {"tilted 30 deg",
       [](auto& v) { v[1].orientation = Quat(Eigen::AngleAxisd(0.52, Vec3::UnitX())); },
       {"level uav2"}},
      {"outside the geofence", [](auto& v) { v[0].position.x() = 5.0; }, {"in_geofence uav1"}},
      {"two drones 0.3 m apart",
       [](auto& v) { v[2].position = v[1].position + Vec3(0.3, 0, 0); },
       {"separation uav2", "separation uav3"}},
  };
  for (const Fault& f : faults) {
    SECTION(f.what) {
      auto lab = clean_lab();
      f.apply(lab);
      const auto checks = run(lab);
      INFO(preflight_failures(checks));
      CHECK(failing(checks) == f.fails);
      CHECK_FALSE(preflight_pass(checks));
      for (const auto& c : checks)
        if (!c.pass) {
          CHECK_FALSE(c.advice.empty());
          CHECK_FALSE(c.settling);  // a real fault: start refuses at once
        }
    }
  }
}

TEST_CASE("preflight: a Y-up stream read as Z-up fails up_axis and says set Y", "[preflight]") {
  auto lab = clean_lab();
  restream(lab, UpAxis::Y, UpAxis::Z);
  const auto checks = run(lab);
  INFO(preflight_failures(checks));
  const auto& up = find(checks, "up_axis", "");
  CHECK_FALSE(up.pass);
  CHECK(up.advice.find("set mocap.up_axis: Y") != std::string::npos);
  CHECK(up.measured == "1 of 3 bodies on the floor and level as Z-up, 3 as Y-up");
  // The floor is a wall now: the bodies off the middle line are off it, and turned ones tilt.
  for (const auto& f : failing(checks))
    CHECK((f == "up_axis" || f.rfind("on_floor", 0) == 0 || f.rfind("level", 0) == 0));
  CHECK(failing(checks).count("on_floor uav1") == 1);
  CHECK(failing(checks).count("level uav3") == 1);  // yaw 0.6 rad becomes a 34 deg tilt

  // The converse: a Z-up stream read as Y-up says set Z.
  auto lab2 = clean_lab();
  restream(lab2, UpAxis::Z, UpAxis::Y);
  PreflightLimits y = sim_limits();
  y.up_axis = UpAxis::Y;
  const auto checks2 = run(lab2, y);
  CHECK_FALSE(find(checks2, "up_axis", "").pass);
  CHECK(find(checks2, "up_axis", "").advice.find("set mocap.up_axis: Z") != std::string::npos);
  // Read the right way round, the same lab passes.
  auto lab3 = clean_lab();
  restream(lab3, UpAxis::Y, UpAxis::Y);
  CHECK(preflight_pass(run(lab3, y)));
}

TEST_CASE("preflight: one body off the floor is on_floor's, not up_axis's", "[preflight]") {
  // Only when the other axis explains every body better is the axis to blame.
  auto lab = clean_lab();
  for (auto& d : lab) d.position.z() = 0.8;  // all on tables
  const auto checks = run(lab);
  CHECK(find(checks, "up_axis", "").pass);
  CHECK(failing(checks) ==
        std::set<std::string>{"on_floor uav1", "on_floor uav2", "on_floor uav3"});
}

TEST_CASE("preflight: a state stream younger than the rate window is rated over its age",
          "[preflight]") {
  auto lab = clean_lab();
  // 1 s of a 10 Hz stream: 10 datagrams in the 2 s window read as 5 Hz by the link.
  lab[1].state_stream_s = 1.0;
  lab[1].state_hz = 5.0;
  auto checks = run(lab);
  CHECK(preflight_pass(checks));
  CHECK(find(checks, "state_stream", "uav2").measured == "10.0 Hz >= 5.0 Hz");
  // The same count over a full window is a 5 Hz stream: passes exactly at the limit ...
  lab[1].state_stream_s = 30;
  CHECK(find(run(lab), "state_stream", "uav2").pass);
  // ... and 4 Hz fails, not settling.
  lab[1].state_hz = 4.0;
  checks = run(lab);
  CHECK_FALSE(find(checks, "state_stream", "uav2").pass);
  CHECK_FALSE(preflight_settling(checks));
}

TEST_CASE("preflight: measurements too young to judge fail as settling", "[preflight]") {
  SECTION("a stream of 0.2 s") {
    auto lab = clean_lab();
    lab[0].state_stream_s = 0.2;
    lab[0].state_hz = 1.0;
    const auto checks = run(lab);
    CHECK(failing(checks) == std::set<std::string>{"state_stream uav1"});
    CHECK(find(checks, "state_stream", "uav1").settling);
    CHECK(preflight_settling(checks));
  }
  SECTION("linked, no state yet: the stream, battery and ground checks wait for it") {
    auto lab = clean_lab();
    lab[0].has_state = false;
    lab[0].state_hz = 0;
    lab[0].state_stream_s = 0;
    lab[0].state_age_s = -1;
    lab[0].battery_pct = -1;
    const auto checks = run(lab);
    CHECK(failing(checks) ==
          std::set<std::string>{"state_stream uav1", "battery uav1", "tello_on_ground uav1"});
    CHECK(preflight_settling(checks));
  }
  SECTION("a serial still being asked for: identity waits; a wrong one does not") {
    auto lab = clean_lab();
    lab[1].identity_problem = "pending: sn? not answered yet";
    lab[1].identity_pending = true;
    auto checks = run(lab);
    CHECK(failing(checks) == std::set<std::string>{"identity uav2"});
    CHECK(preflight_settling(checks));
    lab[1].identity_pending = false;
    checks = run(lab);
    CHECK_FALSE(preflight_settling(checks));
  }
  SECTION("a settling failure next to a real one: waiting cannot help") {
    auto lab = clean_lab();
    lab[0].state_stream_s = 0.2;
    lab[1].battery_pct = 10;
    CHECK_FALSE(preflight_settling(run(lab)));
  }
}

TEST_CASE("preflight: no pose fails the placement checks, pointing at body_fresh", "[preflight]") {
  auto lab = clean_lab();
  lab[2].tracking_valid = false;
  const auto checks = run(lab);
  CHECK(failing(checks) == std::set<std::string>{"body_fresh uav3", "on_floor uav3", "level uav3",
                                                 "in_geofence uav3", "separation uav3"});
  CHECK(find(checks, "level", "uav3").advice == "see body_fresh");
  CHECK(find(checks, "up_axis", "").pass);  // judged on the bodies that have a pose
}

TEST_CASE("preflight: the failures line names check, drone, value and advice", "[preflight]") {
  auto lab = clean_lab();
  lab[1].battery_pct = 12;
  lab[2].link = LinkState::lost;
  const std::string line = preflight_failures(run(lab));
  CHECK(line.rfind("battery uav2: 12 % < 20 % (charge or swap the battery); link uav3: lost (",
                   0) == 0);
}
