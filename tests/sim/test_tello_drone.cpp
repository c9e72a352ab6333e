// The simulated Tello's SDK behaviour: every command, bad arguments, unknown commands, the busy
// refusal, auto-land, battery drain to the floor, reboot, and the state string.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "drone_rig.hpp"
#include "skein/sim/tello_drone.hpp"

using skein::core::Vec3;
using skein::sim::Dynamics;
using skein::sim::Motor;
using skein::sim::TelloDrone;
using skein::sim::TelloParams;
using skein::sim::World;

namespace {

/// These tests pin the ideal firmware (the realistic one: test_tello_firmware.cpp).
TelloParams ideal_params() {
  TelloParams p;
  p.firmware = skein::sim::Firmware::ideal;
  return p;
}

struct Rig : skein::sim::test::DroneRig {
  explicit Rig(TelloParams p = ideal_params(), Dynamics d = {}) : DroneRig(std::move(p), d, 0.0) {}
};

std::map<std::string, std::string> parse_state(const std::string& s,
                                               std::vector<std::string>& keys) {
  std::map<std::string, std::string> out;
  std::size_t i = 0;
  while (i < s.size()) {
    const auto semi = s.find(';', i);
    if (semi == std::string::npos) break;
    const std::string field = s.substr(i, semi - i);
    const auto colon = field.find(':');
    if (colon != std::string::npos) {
      keys.push_back(field.substr(0, colon));
      out[field.substr(0, colon)] = field.substr(colon + 1);
    }
    i = semi + 1;
  }
  return out;
}

using R = std::optional<std::string>;

}  // namespace

TEST_CASE("before `command` the drone is not in SDK mode and ignores everything") {
  Rig r;
  CHECK_FALSE(r.send("takeoff").has_value());
  CHECK_FALSE(r.send("battery?").has_value());
  CHECK_FALSE(r.drone.sdk_mode());
  CHECK(r.send("command\r\n") == R("ok"));
  CHECK(r.drone.sdk_mode());
  CHECK(r.send("command") == R("ok"));
}

TEST_CASE("read commands answer bare values") {
  TelloParams p = ideal_params();
  p.serial = "0TQZKTEST00042";
  p.battery_start_pct = 87.6;
  Rig r(p);
  r.send("command");
  CHECK(r.send("battery?") == R("87"));
  CHECK(r.send("sdk?") == R("30"));
  CHECK(r.send("sn?") == R("0TQZKTEST00042"));
  CHECK(r.send("speed?") == R("100"));
  CHECK(r.send("time?") == R("0"));
  CHECK(r.send("wifi?") == R("90"));
  CHECK(r.send("keepalive") == R("ok"));
  CHECK(r.send("speed 50") == R("ok"));
  CHECK(r.send("speed?") == R("50"));
  CHECK(r.send("speed 9") == R("out of range"));
  CHECK(r.send("speed 101") == R("out of range"));
  CHECK(r.send("speed fast") == R("error"));
  CHECK(r.send("speed") == R("error"));
  CHECK(r.send("battery? now") == R("error"));
  CHECK(r.send("streamon") == R("ok"));
}

TEST_CASE("unknown commands and garbage") {
  Rig r;
  r.send("command");
  CHECK(r.send("flip l") == R("unknown command: flip l"));
  CHECK(r.send("motoron") == R("unknown command: motoron"));
  CHECK(r.send(std::string("\xcc\x01zz", 4)) == R("unknown command: zz"));
  CHECK(r.send("") == R("error"));
}

TEST_CASE("takeoff replies ok only when done, land, moves while landed are refused") {
  Rig r;
  r.send("command");
  CHECK(r.send("forward 50") == R("error Motor stop"));
  CHECK(r.send("land") == R("ok"));  // already down: harmless
  REQUIRE_FALSE(r.send("takeoff").has_value());
  r.run(0.5);
  CHECK(r.deferred.empty());
  CHECK(r.wait_reply() == "ok");
  CHECK(r.world.body(0).pos.z() == Approx(Dynamics{}.takeoff_alt_m));
  CHECK(r.send("takeoff") == R("error"));
  CHECK_FALSE(r.send("land").has_value());
  CHECK(r.wait_reply() == "ok");
  CHECK(r.world.body(0).motor == Motor::landed);
}

TEST_CASE("one non-rc command at a time: busy refusal, rc and emergency still accepted") {
  Rig r;
  r.send("command");
  REQUIRE_FALSE(r.send("takeoff").has_value());
  r.run(0.2);
  CHECK(r.send("battery?") == R("error"));
  CHECK(r.send("forward 50") == R("error"));
  CHECK(r.send("stop") == R("error"));  // stop interrupts moves, not takeoff
  CHECK_FALSE(r.send("rc 0 0 0 0").has_value());
  CHECK(r.wait_reply() == "ok");
  r.deferred.clear();
  CHECK(r.send("battery?") != R("error"));
  CHECK_FALSE(r.send("forward 100").has_value());
  CHECK(r.send("time?") == R("error"));
  CHECK(r.send("emergency") == R("ok"));
  r.run(1.0);
  CHECK(r.world.body(0).motor == Motor::landed);
  CHECK(r.deferred.empty());  // the interrupted move never answers
}

TEST_CASE("move commands: ranges, arguments, execution in the body frame") {
  Rig r;
  r.take_off();
  CHECK(r.send("forward 19") == R("out of range"));
  CHECK(r.send("forward 501") == R("out of range"));
  CHECK(r.send("forward 5x") == R("error"));
  CHECK(r.send("forward") == R("error"));
  CHECK(r.send("forward 50 50") == R("error"));
  CHECK(r.send("cw 0") == R("out of range"));
  CHECK(r.send("ccw 361") == R("out of range"));
  CHECK(r.send("go 10 10 10 50") == R("out of range"));
  CHECK(r.send("go 100 0 0 5") == R("out of range"));
  CHECK(r.send("go 600 0 0 50") == R("out of range"));
  CHECK(r.send("go 100 0 0") == R("error"));
  CHECK(r.send("rc 1 2 3") == R("error"));
  CHECK(r.send("rc 1 2 3 x") == R("error"));
  CHECK(r.send("rc 1 2 3 101") == R("out of range"));

  SECTION("forward follows the heading; cw turns clockwise") {
    r.world.body(0).yaw = 3.14159265358979 / 2;  // facing +y
    const Vec3 p0 = r.world.body(0).pos;
    REQUIRE_FALSE(r.send("forward 50").has_value());
    CHECK(r.wait_reply() == "ok");
    const Vec3 d = r.world.body(0).pos - p0;
    CHECK(d.y() == Approx(0.5).margin(1e-6));
    CHECK(std::abs(d.x()) < 1e-6);
    REQUIRE_FALSE(r.send("cw 90").has_value());
    CHECK(r.wait_reply() == "ok");
    CHECK(r.world.body(0).yaw == Approx(0.0).margin(1e-6));
    REQUIRE_FALSE(r.send("go 0 50 0 50").has_value());  // SDK go: y is LEFT
    CHECK(r.wait_reply() == "ok");
    CHECK((r.world.body(0).pos - p0 - Vec3(0, 1.0, 0)).norm() < 1e-6);
  }
  SECTION("stop interrupts a move and hovers") {
    REQUIRE_FALSE(r.send("forward 300").has_value());
    r.run(0.5);
    CHECK(r.send("stop") == R("ok"));
    CHECK(r.world.body(0).motor == Motor::flying);
    CHECK(r.send("battery?") != R("error"));  // no longer busy
  }
}

TEST_CASE("rc gets no reply and drives the body") {
  Rig r;
  r.take_off();
  CHECK_FALSE(r.send("rc 0 60 0 0").has_value());
  r.run(1.0);
  CHECK(r.world.body(0).pos.x() > 0.2);  // yaw 0: forward is +x
}

TEST_CASE("auto-land after the configured silence, kept alive by any command") {
  TelloParams p = ideal_params();
  p.auto_land_s = 2.0;
  Rig r(p);
  r.take_off();
  for (int k = 0; k < 4; ++k) {  // 4 s of rc keeps it up
    r.send("rc 0 0 0 0");
    r.run(1.0);
  }
  CHECK(r.world.body(0).motor == Motor::flying);
  r.run(2.1);
  CHECK(r.world.body(0).motor == Motor::landing);
  r.run(3.0);
  CHECK(r.world.body(0).motor == Motor::landed);
}

TEST_CASE("battery drains in flight, at the floor the drone lands and refuses motors") {
  TelloParams p = ideal_params();
  p.battery_start_pct = 30;
  p.battery_drain_pct_per_s = 4.0;
  p.battery_floor_pct = 10;
  p.auto_land_s = 100;
  Rig r(p);
  r.send("command");
  r.run(2.0);
  CHECK(r.send("battery?") == R("30"));  // no drain on the ground
  r.take_off();
  const int after_takeoff = std::stoi(*r.send("battery?"));
  CHECK(after_takeoff < 30);
  r.run(10.0);
  CHECK(r.world.body(0).motor == Motor::landed);
  CHECK(std::stoi(*r.send("battery?")) <= 10);
  CHECK(r.send("takeoff") == R("error Motor stop"));
  r.drone.set_battery(80);
  CHECK(r.send("takeoff") == R());
}

TEST_CASE("reboot: silent, then out of SDK mode and landed") {
  Rig r;
  r.take_off();
  r.drone.reboot(r.t, 1.0);
  CHECK(r.drone.silent(r.t));
  CHECK_FALSE(r.send("command").has_value());
  r.run(1.1);
  CHECK_FALSE(r.drone.silent(r.t));
  CHECK(r.world.body(0).motor == Motor::landed);
  CHECK_FALSE(r.drone.sdk_mode());
  CHECK_FALSE(r.send("battery?").has_value());
  CHECK(r.send("command") == R("ok"));
}

TEST_CASE("state string: every SDK 2.0 field, in order, with units from the flight") {
  Rig r;
  r.send("command");
  std::vector<std::string> keys;
  const std::string rest = r.drone.state_string(r.t);
  REQUIRE(rest.size() > 2);
  CHECK(rest.substr(rest.size() - 2) == "\r\n");
  auto f = parse_state(rest, keys);
  const std::vector<std::string> order = {"mid", "x",   "y",    "z",    "mpry",  "pitch", "roll",
                                          "yaw", "vgx", "vgy",  "vgz",  "templ", "temph", "tof",
                                          "h",   "bat", "baro", "time", "agx",   "agy",   "agz"};
  CHECK(keys == order);
  CHECK(f["mid"] == "-1");
  CHECK(f["mpry"] == "0,0,0");
  CHECK(f["h"] == "0");
  CHECK(f["bat"] == "100");
  CHECK(std::stod(f["agz"]) == Approx(-1000.0));
  CHECK(std::stoi(f["tof"]) >= 10);
  const double baro0 = std::stod(f["baro"]);

  r.take_off();
  r.world.body(0).yaw = 30.0 * 3.14159265358979 / 180.0;  // CCW in Skein
  r.send("rc 0 100 0 0");
  r.run(0.3);
  keys.clear();
  f = parse_state(r.drone.state_string(r.t), keys);
  CHECK(f["yaw"] == "-30");  // Tello yaw is clockwise-positive degrees
  CHECK(std::stoi(f["h"]) == Approx(80).margin(2));
  CHECK(std::stoi(f["tof"]) == Approx(80).margin(2));
  CHECK(std::stod(f["baro"]) - baro0 == Approx(0.8).margin(0.02));
  CHECK(std::stoi(f["vgx"]) > 0);  // forward, dm/s
  CHECK(std::abs(std::stoi(f["vgy"])) <= 1);
  CHECK(std::stoi(f["pitch"]) < 0);   // nose down while accelerating forward
  CHECK(std::stod(f["agx"]) > 50.0);  // forward specific force, mg
  CHECK(std::stoi(f["time"]) >= 2);   // motor seconds since takeoff
}

TEST_CASE("access-point mode: the SDK as usual, `ap` answers, reboots later into station mode") {
  TelloParams p = ideal_params();
  p.access_point = true;
  p.serial = "0TQZK123456";
  p.reboot_silent_s = 1.0;
  Rig r(p);
  CHECK(r.drone.access_point());
  CHECK_FALSE(r.send("sn?").has_value());  // not in SDK mode yet
  REQUIRE(r.send("command") == R("ok"));
  CHECK(r.send("sn?") == R("0TQZK123456"));
  CHECK(r.send("sdk?") == R("30"));
  CHECK(r.send("battery?") == R("100"));
  CHECK(r.send("wifi?") == R("90"));
  CHECK(r.send("ap lab") == R("error"));  // wrong argument count: nothing happens
  CHECK(r.send("ap lab secret extra") == R("error"));
  r.run(4.0);
  CHECK(r.drone.reboots() == 0);
  CHECK(r.send("ap lab-wifi secret") == R("OK,drone will reboot in 3s"));
  r.run(2.9);  // "in 3s": still up, still on its access point
  CHECK(r.drone.access_point());
  CHECK(r.drone.reboots() == 0);
  r.run(0.2);
  CHECK(r.drone.reboots() == 1);
  CHECK_FALSE(r.drone.access_point());
  CHECK(r.drone.silent(r.t));
  CHECK_FALSE(r.send("command").has_value());
  r.run(1.0);
  CHECK_FALSE(r.drone.silent(r.t));
  CHECK_FALSE(r.drone.sdk_mode());  // back out of SDK mode, landed
  CHECK(r.world.body(0).motor == Motor::landed);
  CHECK(r.send("command") == R("ok"));
  CHECK(r.send("sn?") == R("0TQZK123456"));
}

TEST_CASE("a plain Tello (SDK 1.3): no SDK 2.0/3.0 commands, ignores `ap`, no mission-pad fields") {
  for (auto fw : {skein::sim::Firmware::ideal, skein::sim::Firmware::realistic}) {
    TelloParams p = ideal_params();
    p.firmware = fw;
    p.faults.garbage = 0.0;
    p.rapid_drop_p = 0.0;
    p.model = skein::sim::TelloModel::plain;
    Rig r(p);
    r.spacing = 0.2;
    CHECK(r.drone.plain());
    REQUIRE(r.send("command") == R("ok"));
    CHECK(r.send("sdk?") == R("unknown command: sdk?"));
    CHECK(r.send("sn?") == R("unknown command: sn?"));
    CHECK(r.send("motoron") == R("unknown command: motoron"));
    CHECK(r.send("mon") == R("unknown command: mon"));
    CHECK(r.send("stop") == R("unknown command: stop"));
    CHECK(r.send("reboot") == R("unknown command: reboot"));
    CHECK_FALSE(r.send("ap lab-wifi secret").has_value());
    CHECK_FALSE(r.send("ap").has_value());
    r.run(5.0);
    CHECK(r.drone.reboots() == 0);
    CHECK_FALSE(r.drone.silent(r.t));
    CHECK(r.send("battery?") == R("100"));  // SDK 1.3 reads still answer
    CHECK(r.send("wifi?") == R("90"));
    std::vector<std::string> keys;
    const std::string st = r.drone.state_string(r.t);
    parse_state(st, keys);
    REQUIRE_FALSE(keys.empty());
    CHECK(keys.front() == "pitch");
    CHECK(std::find(keys.begin(), keys.end(), "mid") == keys.end());
    CHECK(std::find(keys.begin(), keys.end(), "mpry") == keys.end());
    CHECK(std::find(keys.begin(), keys.end(), "agz") != keys.end());
  }
  // An EDU's state string starts with the mission-pad fields.
  Rig edu;
  std::vector<std::string> keys;
  parse_state(edu.drone.state_string(0.0), keys);
  REQUIRE_FALSE(keys.empty());
  CHECK(keys.front() == "mid");
}

TEST_CASE("a placed body rests where it was put, takeoff climbs from there, h counts from there") {
  Rig r;
  REQUIRE(r.world.place(0, Vec3(1.0, -2.0, 0.5), 0.3));
  r.run(0.5);
  CHECK(r.world.body(0).pos.isApprox(Vec3(1.0, -2.0, 0.5)));
  CHECK(r.world.body(0).yaw == Approx(0.3));
  std::vector<std::string> keys;
  CHECK(parse_state(r.drone.state_string(r.t), keys)["h"] == "0");  // landed: the Tello says 0
  r.take_off();
  CHECK(r.world.body(0).pos.z() == Approx(0.5 + r.world.dynamics().takeoff_alt_m));
  CHECK_FALSE(r.world.place(0, Vec3::Zero(), 0.0));  // airborne: refused, unchanged
  CHECK(r.world.body(0).pos.x() == Approx(1.0));
  CHECK(r.send("land").has_value() == false);
  CHECK(r.wait_reply() == "ok");
  CHECK(r.world.body(0).pos.z() == 0.0);  // landing ends on the floor
}
