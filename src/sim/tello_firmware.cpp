// The realistic Tello EDU firmware (Firmware::realistic): the reads in the firmware's format and
// units, the SDK 3.0 commands, dirty replies and reply latency. Pure: `now` injected, randomness
// from the drone's seeded generator. Never run in a control loop (replies allocate).
//
// Sources for the formats (each pinned in tests/sim/test_tello_firmware.cpp):
// - TelloSwift (Xuan Liu, DroneTello.swift) lists each read's raw reply as seen on a drone:
//   `speed?` "100.0", `height?` "15dm" ("the value returned is in dm"), `time?` "11s",
//   `temp?` "85~88C", `battery?` "87", `attitude?` "pitch:0;roll:-1;yaw:0;", `acceleration?`
//   "agx:-5.00;agy:7.00;agz:-999.00;", `baro?` "-102.865509" (m), `tof?` "875mm"
//   ("the value returned is in mm"), `wifi?` "90". The reference (tello-sdk.md) reports the same
//   forms (`tof?` -> `100mm`, `temp?` -> `63~65C`, `height?` -> `10dm`).
// - `active?`: named by users of SDK 3.0 (DJITelloPy#92, from the tellopilots SDK 3.0 thread),
//   no reply recorded in any public source found. We choose `ok` (a control-like answer a client
//   can tell from a number).
// - `reboot`: DJITelloPy and its Rust port send it "without return" (never wait for a reply);
//   no public transcript shows one. We reply nothing: the drone goes down at once.
// - `throwfly`: `ok` comes first, then the drone must be tossed within 5 s (ErnGusMik/python-tello
//   wiki, "when ok is received, gently toss the drone"). The sim cannot be tossed: `ok`, nothing
//   happens.
// - `motoron`: props at low rpm on the ground, the drone does not fly (same wiki); `motoroff`
//   stops them.
// - Video/mission-pad settings (`setfps`, `setbitrate` 0..5, `setresolution`, `downvision`,
//   `port`, `mon`, `moff`, `mdirection`) reply `ok` (DJITelloPy sends them as control commands
//   expecting `ok`); the sim has no video or pads to show. `jump` needs two mission pads: with
//   none in sight the firmware refuses; we answer `error`.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "skein/sim/tello_drone.hpp"
#include "tello_text.hpp"

namespace skein::sim {

using tello_text::iround;
using tello_text::to_int;

bool TelloDrone::chance(double p) {
  if (p <= 0.0) return false;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  return u(rng_) < p;
}

double TelloDrone::reply_delay_s() {
  if (!realistic()) return 0.0;
  // One measured EDU transcript: command -> reply 43-51 ms (issue 12); a knob with jitter.
  std::uniform_real_distribution<double> j(-params_.reply_jitter_s, params_.reply_jitter_s);
  return std::max(0.0, params_.reply_latency_s + j(rng_));
}

void TelloDrone::script_reply(std::string text, int count) {
  for (int k = 0; k < count; ++k) scripted_.push_back(text);
}

std::optional<std::string> TelloDrone::dirty(std::optional<std::string> reply) {
  if (!reply) return reply;
  // "The drone sometimes answers a single garbage byte (0xCC or 0xFF)" (tello-sdk.md).
  auto garbage = [this] { return std::string(1, static_cast<char>(chance(0.5) ? 0xCC : 0xFF)); };
  if (!scripted_.empty()) {
    std::string s = std::move(scripted_.front());
    scripted_.pop_front();
    return s == "garbage" ? garbage() : s;
  }
  if (realistic() && chance(params_.faults.garbage)) return garbage();
  return reply;
}

std::optional<std::string> TelloDrone::refused() {
  // The error replies seen in the wild (tello-sdk.md): each a knob on control/set commands; the
  // command is then not carried out.
  const FirmwareFaults& f = params_.faults;
  if (chance(f.error)) return "error";
  if (chance(f.motor_stop)) return "error Motor stop";
  if (chance(f.not_joystick)) return "error Not joystick";
  if (chance(f.no_valid_imu)) return "error No valid imu";
  if (chance(f.auto_land)) return "error Auto land";
  return std::nullopt;
}

int TelloDrone::height_dm() const {
  const Body& b = world_.body(index_);  // relative to where it took off (World::place)
  return std::max(0, iround((b.pos.z() - b.ground_z) * 10.0));
}

int TelloDrone::tof_cm() const {
  // Whole cm, a floor of 10 on the ground (the reference's resting packet: tof:10).
  const Body& b = world_.body(index_);
  return std::max(10, iround((b.pos.z() - b.ground_z) * 100.0));
}

std::optional<std::string> TelloDrone::read(std::string_view verb) {
  const Body& b = world_.body(index_);
  char buf[96];
  if (verb == "speed?") {
    std::snprintf(buf, sizeof buf, "%.1f", static_cast<double>(speed_cm_s_));  // "100.0"
    return buf;
  }
  if (verb == "time?") return std::to_string(iround(std::floor(b.motor_time_s))) + "s";  // "11s"
  if (verb == "height?") return std::to_string(height_dm()) + "dm";                      // "10dm"
  if (verb == "tof?") return std::to_string(tof_cm() * 10) + "mm";                       // "100mm"
  if (verb == "temp?") {
    const int lo = 60 + std::min(25, iround(b.motor_time_s / 30.0));
    return std::to_string(lo) + "~" + std::to_string(lo + 2) + "C";  // "63~65C"
  }
  if (verb == "baro?") {
    std::snprintf(buf, sizeof buf, "%.6f", params_.baro_base_m + b.pos.z());  // m, "-102.865509"
    return buf;
  }
  if (verb == "attitude?") {
    double pitch = 0, roll = 0;
    world_.tilt(index_, pitch, roll);
    const double deg = 180.0 / tello_text::kPi;
    int yaw = iround(-b.yaw * deg);  // clockwise positive, as in the state string
    if (yaw <= -180) yaw += 360;
    if (yaw > 180) yaw -= 360;
    std::snprintf(buf, sizeof buf, "pitch:%d;roll:%d;yaw:%d;", iround(pitch * deg),
                  iround(roll * deg), yaw);
    return buf;
  }
  if (verb == "acceleration?") {
    const double g = world_.dynamics().gravity;
    const core::Vec3 f(std::cos(b.yaw), std::sin(b.yaw), 0),
        r(std::sin(b.yaw), -std::cos(b.yaw), 0);
    const core::Vec3 sf = b.acc + core::Vec3(0, 0, g);
    const core::Vec3 ag = core::Vec3(sf.dot(f), sf.dot(r), -sf.z()) / g * 1000.0 + acc_bias_;
    std::snprintf(buf, sizeof buf, "agx:%.2f;agy:%.2f;agz:%.2f;", std::round(ag.x()),
                  std::round(ag.y()), std::round(ag.z()));
    return buf;
  }
  if (verb == "active?") return std::string("ok");  // no public reply found: our choice
  return std::nullopt;
}

std::optional<std::optional<std::string>> TelloDrone::firmware_command(
    const std::vector<std::string_view>& tok, double now) {
  using R = std::optional<std::string>;
  const std::string_view verb = tok[0];
  const std::size_t n = tok.size() - 1;  // argument count
  const Body& b = world_.body(index_);
  const bool landed = b.motor == Motor::landed;
  auto int_in = [&](std::size_t k, int lo, int hi) {
    const auto v = to_int(tok[k]);
    return v && *v >= lo && *v <= hi;
  };
  auto one_of = [&](std::size_t k, std::initializer_list<std::string_view> set) {
    return std::find(set.begin(), set.end(), tok[k]) != set.end();
  };
  if (n == 0)
    if (R r = read(verb)) return r;
  if (verb == "motoron" && n == 0) {
    if (!landed) return R("error");
    if (battery_dead_ || battery_ <= params_.battery_floor_pct) return R("error Motor stop");
    motors_idle_ = true;
    return R("ok");
  }
  if (verb == "motoroff" && n == 0) {
    if (!landed) return R("error");
    motors_idle_ = false;
    return R("ok");
  }
  if (verb == "reboot" && n == 0) {
    reboot(now, params_.reboot_silent_s);
    return R();
  }
  if (verb == "port") {  // port <state> <video>: the state stream moves (the lab reads it)
    if (n != 2) return R("error");
    if (!int_in(1, 1025, 65535) || !int_in(2, 1025, 65535)) return R("out of range");
    state_port_ = *to_int(tok[1]);
    return R("ok");
  }
  if (verb == "setfps") return R(n == 1 && one_of(1, {"high", "middle", "low"}) ? "ok" : "error");
  if (verb == "setbitrate") return R(n == 1 && int_in(1, 0, 5) ? "ok" : "error");
  if (verb == "setresolution") return R(n == 1 && one_of(1, {"high", "low"}) ? "ok" : "error");
  if (verb == "downvision") return R(n == 1 && one_of(1, {"0", "1"}) ? "ok" : "error");
  if (verb == "mon" || verb == "moff") return R(n == 0 ? "ok" : "error");
  if (verb == "mdirection") return R(n == 1 && int_in(1, 0, 2) ? "ok" : "error");
  if (verb == "throwfly") return R(n == 0 ? "ok" : "error");
  if (verb == "jump") return R("error");  // needs mission pads: none in the sim
  if (verb == "flip") {
    if (n != 1 || !one_of(1, {"l", "r", "f", "b"})) return R("error");
    if (landed || battery_dead_) return R("error Motor stop");
    if (b.motor != Motor::flying) return R("error");
    // A flip ends where it started: a zero move that completes with `ok` when done.
    if (!start_world_move(core::Vec3::Zero(), 0.0, 1.0)) return R("error");
    return R();
  }
  if (verb == "curve") {  // curve x1 y1 z1 x2 y2 z2 speed: flown here as a line to the end point
    if (n != 7) return R("error");
    int v[7];
    for (std::size_t k = 0; k < 7; ++k) {
      const auto x = to_int(tok[k + 1]);
      if (!x) return R("error");
      v[k] = *x;
    }
    for (int k = 0; k < 6; ++k)
      if (v[k] < -500 || v[k] > 500) return R("out of range");
    if (v[6] < 10 || v[6] > 60) return R("out of range");
    if (landed || battery_dead_) return R("error Motor stop");
    // SDK axes: x forward, y left, z up (cm), as `go`.
    if (!start_world_move(core::Vec3(v[3], -v[4], v[5]) / 100.0, 0.0, v[6] / 100.0))
      return R("error");
    return R();
  }
  return std::nullopt;
}

}  // namespace skein::sim
