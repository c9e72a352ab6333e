// The realistic Tello firmware (TelloParams::firmware = realistic): formats of every read (each
// pinned with its public source in src/sim/tello_firmware.cpp), no reply to emergency, SDK 3.0
// commands, takeoff timing, dropped rapid commands, dirty replies, the noisy state, determinism.
#include <catch2/catch.hpp>

#include <cmath>
#include <optional>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "drone_rig.hpp"
#include "skein/sim/tello_drone.hpp"

using skein::sim::Firmware;
using skein::sim::Motor;
using skein::sim::TelloDrone;
using skein::sim::TelloParams;
using skein::sim::World;

namespace {

/// Realistic firmware, no random dirt unless a test asks for it.
TelloParams clean() {
  TelloParams p;
  p.firmware = Firmware::realistic;
  p.faults.garbage = 0.0;
  p.rapid_drop_p = 0.0;
  return p;
}

struct Rig : skein::sim::test::DroneRig {
  explicit Rig(TelloParams p = clean()) : DroneRig(std::move(p), {}, 0.2) {}  // commands apart
};

bool matches(const std::optional<std::string>& r, const char* re) {
  return r && std::regex_match(*r, std::regex(re));
}

}  // namespace

TEST_CASE("realistic firmware: emergency gets no reply and the body falls") {
  Rig r;
  r.take_off();
  CHECK_FALSE(r.send("emergency").has_value());
  CHECK(r.world.body(0).motor == Motor::falling);
  Rig ideal([] {
    TelloParams p;
    p.firmware = Firmware::ideal;
    return p;
  }());
  REQUIRE(ideal.send("command") == std::optional<std::string>("ok"));
  CHECK(ideal.send("emergency") == std::optional<std::string>("ok"));
}

TEST_CASE("realistic firmware: every read answers in the firmware's format and units") {
  Rig r;
  REQUIRE(r.send("command") == std::optional<std::string>("ok"));
  CHECK(r.send("speed?") == std::optional<std::string>("100.0"));  // TelloSwift: "100.0"
  CHECK(r.send("time?") == std::optional<std::string>("0s"));      // "11s"
  CHECK(r.send("height?") == std::optional<std::string>("0dm"));   // "15dm"
  CHECK(r.send("tof?") == std::optional<std::string>("100mm"));    // floor of 10 cm on ground
  CHECK(matches(r.send("temp?"), R"(\d+~\d+C)"));                  // "85~88C"
  CHECK(matches(r.send("attitude?"), R"(pitch:-?\d+;roll:-?\d+;yaw:-?\d+;)"));
  CHECK(matches(r.send("acceleration?"), R"(agx:-?\d+\.00;agy:-?\d+\.00;agz:-?\d+\.00;)"));
  CHECK(matches(r.send("baro?"), R"(-?\d+\.\d{6})"));  // "-102.865509" (m)
  CHECK(r.send("battery?") == std::optional<std::string>("100"));
  CHECK(r.send("wifi?") == std::optional<std::string>("90"));
  CHECK(r.send("sdk?") == std::optional<std::string>("30"));
  CHECK(r.send("sn?") == std::optional<std::string>("0TQZKSIM000001"));
  CHECK(r.send("active?") == std::optional<std::string>("ok"));
  CHECK(r.send("speed 55") == std::optional<std::string>("ok"));
  CHECK(r.send("speed?") == std::optional<std::string>("55.0"));
  r.take_off();
  const auto h = r.send("height?");
  REQUIRE(matches(h, R"(\d+dm)"));
  CHECK(std::stoi(*h) == static_cast<int>(std::lround(r.world.body(0).pos.z() * 10)));
  const auto tof = r.send("tof?");
  REQUIRE(matches(tof, R"(\d+0mm)"));  // whole cm, told in mm
  CHECK(std::abs(std::stoi(*tof) - r.world.body(0).pos.z() * 1000) <= 10);
  CHECK(std::stoi(*r.send("time?")) >= 5);  // the motors ran through the takeoff
}

TEST_CASE("realistic firmware: takeoff replies ok 5 to 7 s after the command, seeded") {
  std::set<long> durations;
  for (std::uint32_t seed = 1; seed <= 5; ++seed) {
    TelloParams p = clean();
    p.seed = seed;
    Rig r(p);
    const double d = r.take_off();
    CHECK(d >= 5.0 - 0.06);
    CHECK(d <= 7.0 + 0.06);
    durations.insert(std::lround(d * 100));
    Rig again(p);
    CHECK(std::lround(again.take_off() * 100) == std::lround(d * 100));  // deterministic
  }
  CHECK(durations.size() > 1);  // random within the range
}

TEST_CASE("realistic firmware: non-rc commands closer than the window are dropped by the knob") {
  TelloParams p = clean();
  p.rapid_drop_p = 1.0;
  Rig r(p);
  REQUIRE(r.send("command") == std::optional<std::string>("ok"));
  REQUIRE(r.drone.handle("battery?", r.t + 0.5).has_value());
  CHECK_FALSE(r.drone.handle("battery?", r.t + 0.52).has_value());  // 20 ms later: dropped
  CHECK_FALSE(r.drone.handle("rc 0 0 0 0", r.t + 0.53).has_value());
  CHECK(r.drone.handle("battery?", r.t + 0.8).has_value());  // spaced: answered
}

TEST_CASE("realistic firmware: reboot reboots, silent, then command needed again") {
  TelloParams p = clean();
  p.reboot_silent_s = 2.0;
  Rig r(p);
  r.take_off();
  CHECK_FALSE(r.send("reboot").has_value());
  CHECK(r.drone.silent(r.t));
  CHECK_FALSE(r.drone.sdk_mode());
  CHECK(r.world.body(0).motor == Motor::falling);
  r.run(2.5);
  CHECK_FALSE(r.drone.silent(r.t));
  CHECK_FALSE(r.send("battery?").has_value());  // out of SDK mode: ignored
  CHECK(r.send("command") == std::optional<std::string>("ok"));
}

TEST_CASE("realistic firmware: motoron idles on the ground, takeoff from it, motoroff") {
  Rig r;
  REQUIRE(r.send("command") == std::optional<std::string>("ok"));
  CHECK(r.send("motoron") == std::optional<std::string>("ok"));
  r.run(3.1);
  CHECK(r.world.body(0).motor == Motor::landed);
  CHECK(r.drone.battery_pct() < 100.0);
  CHECK(r.send("time?") == std::optional<std::string>("3s"));
  CHECK(r.send("motoroff") == std::optional<std::string>("ok"));
  const double bat = r.drone.battery_pct();
  r.run(2.0);
  CHECK(r.drone.battery_pct() == bat);
  CHECK(r.send("motoron") == std::optional<std::string>("ok"));
  REQUIRE_FALSE(r.send("takeoff").has_value());
  CHECK(r.wait_reply() == "ok");
  CHECK(r.world.body(0).motor == Motor::flying);
}

TEST_CASE("realistic firmware: SDK 3.0 settings, port, flip, curve, jump, throwfly") {
  Rig r;
  REQUIRE(r.send("command") == std::optional<std::string>("ok"));
  for (const char* c : {"setfps high", "setbitrate 3", "setresolution low", "downvision 1", "mon",
                        "moff", "mdirection 2", "keepalive", "throwfly"})
    CHECK(r.send(c) == std::optional<std::string>("ok"));
  for (const char* c : {"setfps fast", "setbitrate 9", "setresolution", "downvision 2",
                        "mdirection 3", "port 8890", "flip x", "curve 1 2"})
    CHECK(r.send(c) == std::optional<std::string>("error"));
  CHECK(r.send("port 80 11111") == std::optional<std::string>("out of range"));
  CHECK(r.send("port 9890 11111") == std::optional<std::string>("ok"));
  CHECK(r.drone.state_port() == 9890);
  CHECK(r.send("jump 100 0 100 50 0 m1 m2") == std::optional<std::string>("error"));
  CHECK(r.send("flip l") == std::optional<std::string>("error Motor stop"));  // landed
  r.take_off();
  CHECK_FALSE(r.send("flip f").has_value());
  CHECK(r.wait_reply() == "ok");
  const auto start = r.world.body(0).pos;
  CHECK_FALSE(r.send("curve 20 20 0 100 0 0 50").has_value());
  CHECK(r.wait_reply() == "ok");
  CHECK((r.world.body(0).pos - start).x() == Approx(1.0).margin(0.05));
}

TEST_CASE("realistic firmware: moves end near their target, not on it") {
  Rig r;
  r.take_off();
  int off = 0;
  for (int k = 0; k < 4; ++k) {
    const auto before = r.world.body(0).pos;
    REQUIRE_FALSE(r.send(k % 2 ? "back 100" : "forward 100").has_value());
    REQUIRE(r.wait_reply() == "ok");
    const double moved = std::abs((r.world.body(0).pos - before).x());
    CHECK(moved == Approx(1.0).margin(0.031));
    if (std::abs(moved - 1.0) > 0.002) ++off;
  }
  CHECK(off > 0);
}

TEST_CASE("realistic firmware: garbage and error replies under their knobs") {
  const std::pair<double skein::sim::FirmwareFaults::*, const char*> knobs[] = {
      {&skein::sim::FirmwareFaults::error, "error"},
      {&skein::sim::FirmwareFaults::motor_stop, "error Motor stop"},
      {&skein::sim::FirmwareFaults::not_joystick, "error Not joystick"},
      {&skein::sim::FirmwareFaults::no_valid_imu, "error No valid imu"},
      {&skein::sim::FirmwareFaults::auto_land, "error Auto land"}};
  for (const auto& [knob, text] : knobs) {
    TelloParams p = clean();
    p.faults.*knob = 1.0;
    Rig r(p);
    REQUIRE(r.send("command") == std::optional<std::string>("ok"));
    CHECK(r.send("takeoff") == std::optional<std::string>(text));
    CHECK(r.world.body(0).motor == Motor::landed);                   // refused: not carried out
    CHECK(r.send("battery?") == std::optional<std::string>("100"));  // reads are not refused
  }
  TelloParams p = clean();
  p.faults.garbage = 1.0;
  Rig g(p);
  const auto r = g.send("command");
  REQUIRE(r.has_value());
  REQUIRE(r->size() == 1);
  CHECK(
      (static_cast<unsigned char>((*r)[0]) == 0xCC || static_cast<unsigned char>((*r)[0]) == 0xFF));
}

TEST_CASE("scripted reply faults replace the next replies, in either firmware") {
  for (Firmware fw : {Firmware::realistic, Firmware::ideal}) {
    TelloParams p = clean();
    p.firmware = fw;
    Rig r(p);
    REQUIRE(r.send("command") == std::optional<std::string>("ok"));
    r.drone.script_reply("error No valid imu", 2);
    CHECK(r.send("battery?") == std::optional<std::string>("error No valid imu"));
    CHECK(r.send("battery?") == std::optional<std::string>("error No valid imu"));
    CHECK(r.send("battery?") == std::optional<std::string>("100"));
    r.drone.script_reply("garbage", 1);
    const auto g = r.send("battery?");
    REQUIRE(g.has_value());
    CHECK(g->size() == 1);
  }
}

TEST_CASE("realistic firmware: the state string is noisy, h and tof quantised") {
  Rig r;
  REQUIRE(r.send("command") == std::optional<std::string>("ok"));
  std::set<std::string> agx, agy, baro;
  for (int k = 0; k < 20; ++k) {
    r.run(0.1);
    const std::string s = r.drone.state_string(r.t);
    std::smatch m;
    REQUIRE(std::regex_search(
        s, m,
        std::regex(
            R"(tof:(\d+);h:(\d+);.*baro:([-\d.]+);.*agx:([-\d.]+);agy:([-\d.]+);agz:([-\d.]+);)")));
    CHECK(m[1] == "10");  // on the ground: the floor value
    CHECK(m[2] == "0");
    baro.insert(m[3]);
    agx.insert(m[4]);
    agy.insert(m[5]);
    CHECK(std::abs(std::stod(m[6]) + 1000.0) < 60.0);
  }
  CHECK(agx.size() > 3);
  CHECK(agy.size() > 3);
  CHECK(baro.size() > 3);
  CHECK(agx.count("0.00") + agx.count("-0.00") < agx.size());
  r.take_off();
  const std::string s = r.drone.state_string(r.t);
  std::smatch m;
  REQUIRE(std::regex_search(s, m, std::regex(R"(;h:(\d+);)")));
  CHECK(std::stoi(m[1]) % 10 == 0);  // h from the height in dm
  CHECK(std::stoi(m[1]) > 0);
}
