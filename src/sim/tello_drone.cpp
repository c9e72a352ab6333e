#include "skein/sim/tello_drone.hpp"

#include "tello_text.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <vector>

namespace skein::sim {

using tello_text::iround;
using tello_text::printable;
using tello_text::split;
using tello_text::to_int;
using tello_text::trim;
constexpr double kPi = tello_text::kPi;

TelloDrone::TelloDrone(World& world, std::size_t index, TelloParams params)
    : world_(world),
      index_(index),
      params_(std::move(params)),
      battery_(params_.battery_start_pct),
      access_point_(params_.access_point) {
  std::seed_seq seq{params_.seed, static_cast<std::uint32_t>(index)};
  rng_.seed(seq);
  if (realistic()) {
    // A resting Tello's IMU reads tens of mg off (0, 0, -1000): the reference's real packet shows
    // agx:10.00;agy:-98.00;agz:-988.00 on the ground (tello-sdk.md). A fixed bias per drone.
    std::uniform_real_distribution<double> b(-20.0, 20.0);
    acc_bias_ = core::Vec3(b(rng_), b(rng_), b(rng_));
  }
}

void TelloDrone::set_battery(double pct) noexcept {
  battery_ = std::clamp(pct, 0.0, 100.0);
  if (battery_ > params_.battery_floor_pct) battery_dead_ = false;  // a fresh battery
}

void TelloDrone::reboot(double now, double silent_s) noexcept {
  world_.emergency(index_);
  sdk_mode_ = false;
  pending_ = Pending::none;
  auto_landing_ = false;
  motors_idle_ = false;
  state_port_ = 0;
  ap_reboot_at_ = -1.0;
  ++reboots_;
  silent_until_ = now + std::max(0.0, silent_s);
}

std::optional<std::string> TelloDrone::handle(std::string_view raw, double now) {
  if (silent(now)) return std::nullopt;
  const std::string_view cmd = trim(raw);
  if (!sdk_mode_) {
    if (cmd != "command") return std::nullopt;  // not in SDK mode: ignored like a real Tello
    sdk_mode_ = true;
    last_command_ = now;
    last_non_rc_ = now;
    return dirty("ok");
  }
  const bool rc = cmd.substr(0, 3) == "rc " || cmd == "rc";
  if (!rc && realistic()) {
    // Back-to-back commands closer than ~0.1 s are reported dropped (tello-sdk.md, timing rules).
    const bool rapid = now - last_non_rc_ < params_.rapid_window_s;
    last_non_rc_ = now;
    if (rapid && chance(params_.rapid_drop_p)) return std::nullopt;
  }
  last_command_ = now;
  return dirty(execute(cmd, now));
}

bool TelloDrone::sdk13(std::string_view verb) {
  // The SDK 1.3 guide's commands (a plain Tello's latest firmware): everything else was added by
  // SDK 2.0 (EDU) or 3.0.
  static constexpr std::string_view kSdk13[] = {
      "command",  "takeoff", "land",    "streamon", "streamoff", "emergency", "up",
      "down",     "left",    "right",   "forward",  "back",      "cw",        "ccw",
      "flip",     "go",      "curve",   "speed",    "rc",        "wifi",      "speed?",
      "battery?", "time?",   "height?", "temp?",    "attitude?", "baro?",     "acceleration?",
      "tof?",     "wifi?"};
  return std::find(std::begin(kSdk13), std::end(kSdk13), verb) != std::end(kSdk13);
}

std::optional<std::string> TelloDrone::execute(std::string_view cmd, double now) {
  const std::vector<std::string_view> tok = split(cmd);
  if (tok.empty()) return "error";
  const std::string_view verb = tok[0];
  const Body& body = world_.body(index_);
  const bool busy = pending_ != Pending::none;
  if (plain() && !sdk13(verb)) {
    if (verb == "ap") return std::nullopt;  // a plain Tello ignores `ap`: no reply, no reboot
    return "unknown command: " + printable(cmd);
  }

  if (verb == "rc") {
    if (tok.size() != 5) return "error";
    int v[4];
    for (int k = 0; k < 4; ++k) {
      const auto x = to_int(tok[k + 1]);
      if (!x) return "error";
      v[k] = *x;
    }
    for (int k = 0; k < 4; ++k)
      if (v[k] < -100 || v[k] > 100) return "out of range";
    world_.set_rc(index_, Rc{v[0], v[1], v[2], v[3]}, now);
    return std::nullopt;  // real drones never answer rc
  }
  if (verb == "emergency" && tok.size() == 1) {
    world_.emergency(index_);
    pending_ = Pending::none;
    motors_idle_ = false;
    // Real drones send nothing: the motors stop at once (DJITelloPy#125, dji-sdk/Tello-Python#85;
    // DJITelloPy sends it without waiting). Ideal keeps the old `ok`.
    if (realistic()) return std::nullopt;
    return "ok";
  }
  if (verb == "stop" && tok.size() == 1) {
    if (pending_ == Pending::takeoff || pending_ == Pending::land) return "error";
    if (pending_ == Pending::move) pending_ = Pending::none;  // the move gets no reply of its own
    world_.stop(index_);
    return "ok";
  }
  if (busy) return "error";  // one non-rc command at a time
  if (verb == "ap") {        // ap <ssid> <password>: join that network, reboot into station mode
    if (tok.size() != 3) return "error";
    ap_reboot_at_ = now + params_.ap_reboot_s;
    return "OK,drone will reboot in 3s";
  }
  if (realistic()) {
    if (verb.back() != '?' && verb != "command")
      if (auto r = refused()) return r;
    if (auto r = firmware_command(tok, now)) return *r;
  }

  if (tok.size() == 1) {
    if (verb == "command" || verb == "keepalive" || verb == "streamon" || verb == "streamoff")
      return "ok";
    if (verb == "takeoff") {
      if (battery_dead_ || battery_ <= params_.battery_floor_pct) return "error Motor stop";
      if (!world_.takeoff(index_)) return "error";
      pending_ = Pending::takeoff;
      motors_idle_ = false;
      if (realistic()) {
        // takeoff replies `ok` only when done, ~5-7 s after the command (tello-sdk.md).
        std::uniform_real_distribution<double> t(params_.takeoff_min_s, params_.takeoff_max_s);
        takeoff_due_ = now + t(rng_);
      }
      return std::nullopt;
    }
    if (verb == "land") {
      if (body.motor == Motor::landed) return "ok";
      if (!world_.land(index_)) return "error";
      pending_ = Pending::land;
      return std::nullopt;
    }
    if (verb == "battery?") return std::to_string(iround(std::floor(battery_)));
    if (verb == "sdk?") return std::to_string(params_.sdk_version);
    if (verb == "sn?") return params_.serial;
    if (verb == "speed?") return std::to_string(speed_cm_s_);
    if (verb == "time?") return std::to_string(iround(std::floor(body.motor_time_s)));
    if (verb == "wifi?") return std::to_string(params_.wifi_snr);
  }
  if (verb == "speed") {
    if (tok.size() != 2) return "error";
    const auto v = to_int(tok[1]);
    if (!v) return "error";
    if (*v < 10 || *v > 100) return "out of range";
    speed_cm_s_ = *v;
    return "ok";
  }
  static constexpr std::string_view kMoves[] = {"up",   "down", "left", "right", "forward",
                                                "back", "cw",   "ccw",  "go"};
  if (std::find(std::begin(kMoves), std::end(kMoves), verb) != std::end(kMoves)) {
    const std::size_t args_at = verb.size();
    return start_move(verb, cmd.substr(std::min(args_at, cmd.size())));
  }
  // Known verbs with a wrong argument count are errors, not unknown commands.
  static constexpr std::string_view kKnown[] = {
      "command", "keepalive", "streamon", "streamoff", "takeoff", "land",      "battery?",
      "sdk?",    "sn?",       "speed?",   "time?",     "wifi?",   "emergency", "stop"};
  if (std::find(std::begin(kKnown), std::end(kKnown), verb) != std::end(kKnown)) return "error";
  return "unknown command: " + printable(cmd);
}

std::optional<std::string> TelloDrone::start_move(std::string_view verb, std::string_view args) {
  const std::vector<std::string_view> tok = split(args);
  const bool go = verb == "go";
  if (tok.size() != (go ? 4u : 1u)) return "error";
  int v[4] = {0, 0, 0, 0};
  for (std::size_t k = 0; k < tok.size(); ++k) {
    const auto x = to_int(tok[k]);
    if (!x) return "error";
    v[k] = *x;
  }
  core::Vec3 delta = core::Vec3::Zero();  // body frame: x forward, y right, z up (m)
  double turn_cw = 0.0;
  double speed = speed_cm_s_ / 100.0;
  if (go) {
    for (int k = 0; k < 3; ++k)
      if (v[k] < -500 || v[k] > 500) return "out of range";
    if (v[3] < 10 || v[3] > 100) return "out of range";
    if (std::abs(v[0]) <= 20 && std::abs(v[1]) <= 20 && std::abs(v[2]) <= 20) return "out of range";
    // SDK `go x y z`: x forward, y LEFT, z up (cm).
    delta = core::Vec3(v[0], -v[1], v[2]) / 100.0;
    speed = v[3] / 100.0;
  } else if (verb == "cw" || verb == "ccw") {
    if (v[0] < 1 || v[0] > 360) return "out of range";
    turn_cw = (verb == "cw" ? 1.0 : -1.0) * v[0] * kPi / 180.0;
  } else {
    if (v[0] < 20 || v[0] > 500) return "out of range";
    const double d = v[0] / 100.0;
    if (verb == "up") delta.z() = d;
    if (verb == "down") delta.z() = -d;
    if (verb == "forward") delta.x() = d;
    if (verb == "back") delta.x() = -d;
    if (verb == "right") delta.y() = d;
    if (verb == "left") delta.y() = -d;
  }
  const Motor m = world_.body(index_).motor;
  if (m == Motor::landed || battery_dead_) return "error Motor stop";
  if (!start_world_move(delta, turn_cw, speed)) return "error";
  return std::nullopt;
}

bool TelloDrone::start_world_move(const core::Vec3& delta, double turn_cw, double speed) {
  core::Vec3 d = delta;
  if (realistic() && d.norm() > 0 && params_.move_error_m > 0) {
    // Moves end near their target, not on it: the Tello's downward vision holds position to a
    // few cm (issue 12). Uniform error per axis.
    std::uniform_real_distribution<double> e(-params_.move_error_m, params_.move_error_m);
    d += core::Vec3(e(rng_), e(rng_), e(rng_));
  }
  if (!world_.move(index_, d, turn_cw, speed)) return false;
  pending_ = Pending::move;
  return true;
}

std::optional<std::string> TelloDrone::update(double now, double dt) {
  if (ap_reboot_at_ >= 0.0 && now >= ap_reboot_at_) {  // `ap`: back in station mode
    reboot(now, params_.reboot_silent_s);
    access_point_ = false;
    return std::nullopt;
  }
  const Body& b = world_.body(index_);
  std::optional<std::string> reply;
  if (b.motor != Motor::landed && b.motor != Motor::falling)
    battery_ = std::max(0.0, battery_ - params_.battery_drain_pct_per_s * dt);
  if (motors_idle_ && b.motor == Motor::landed) {  // `motoron`: props at idle on the ground
    battery_ = std::max(0.0, battery_ - params_.battery_drain_pct_per_s * dt);
    world_.body(index_).motor_time_s += dt;
    if (battery_ <= params_.battery_floor_pct) motors_idle_ = false;
  }
  const bool airborne_ctl =
      b.motor == Motor::flying || b.motor == Motor::moving || b.motor == Motor::taking_off;
  if (battery_ <= params_.battery_floor_pct && !battery_dead_) {
    battery_dead_ = true;
    if (airborne_ctl) {
      if (pending_ != Pending::none && pending_ != Pending::land) reply = "error Motor stop";
      world_.land(index_);
      pending_ = Pending::none;
    }
  } else if (sdk_mode_ && b.motor == Motor::flying && pending_ == Pending::none &&
             now - last_command_ >= params_.auto_land_s) {
    // The silence is counted from the last command or the end of the last action.
    world_.land(index_);
    pending_ = Pending::none;
    auto_landing_ = true;
  }
  switch (pending_) {
    case Pending::none:
      break;
    case Pending::takeoff:
      if (b.motor == Motor::flying && (!realistic() || now >= takeoff_due_))
        pending_ = Pending::none, reply = "ok";
      else if (b.motor == Motor::landed)
        pending_ = Pending::none, reply = "error";
      break;
    case Pending::land:
      if (b.motor == Motor::landed) pending_ = Pending::none, reply = "ok";
      break;
    case Pending::move:
      if (b.motor == Motor::flying)
        pending_ = Pending::none, reply = "ok";
      else if (b.motor != Motor::moving)
        pending_ = Pending::none, reply = "error";
      break;
  }
  if (reply) last_command_ = now;  // an action just ended: the silence starts now
  if (b.motor == Motor::landed) auto_landing_ = false;
  if (!reply) return reply;
  return dirty(std::move(reply));
}

std::string TelloDrone::state_string(double /*now*/) {
  const Body& b = world_.body(index_);
  double pitch = 0, roll = 0;
  world_.tilt(index_, pitch, roll);
  const double deg = 180.0 / kPi;
  // Tello yaw: degrees, clockwise positive (the opposite of Skein's CCW yaw).
  int yaw = iround(-b.yaw * deg);
  if (yaw <= -180) yaw += 360;
  if (yaw > 180) yaw -= 360;
  // Velocities and accelerations in the body frame x forward, y right, z down.
  const core::Vec3 f(std::cos(b.yaw), std::sin(b.yaw), 0), r(std::sin(b.yaw), -std::cos(b.yaw), 0);
  const double g = world_.dynamics().gravity;
  const core::Vec3 sf = b.acc + core::Vec3(0, 0, g);  // specific force a - g (g points down)
  const int vgx = iround(b.vel.dot(f) * 10), vgy = iround(b.vel.dot(r) * 10),
            vgz = iround(-b.vel.z() * 10);  // dm/s
  int templ = 60 + std::min(25, iround(b.motor_time_s / 30.0));
  int h = iround((b.pos.z() - b.ground_z) * 100);  // above where it took off (World::place)
  int tof = std::max(10, h);
  double baro = params_.baro_base_m + b.pos.z();
  core::Vec3 ag(sf.dot(f) / g * 1000.0, sf.dot(r) / g * 1000.0, -sf.z() / g * 1000.0);  // mg
  if (realistic()) {
    // Sensor noise: accelerations (bias + a few mg of noise; the reference's resting packet reads
    // agx:10.00;agy:-98.00;agz:-988.00), barometer jitter of several cm, h from the height in dm
    // (`height?` answers dm: TelloSwift DroneTello.swift "15dm"), tof in whole cm with a floor of
    // 10 on the ground (the reference's resting packet: tof:10;h:0).
    std::normal_distribution<double> n(0.0, 1.0);
    ag += acc_bias_ + core::Vec3(n(rng_), n(rng_), n(rng_)) * 4.0;
    for (int k = 0; k < 3; ++k) ag[k] = std::round(ag[k]);  // whole mg, printed "10.00"
    baro += 0.08 * n(rng_);
    h = 10 * height_dm();
    tof = tof_cm();
    if (n(rng_) > 1.5) templ += 1;  // a degree of flicker on the drift over motor time
  }
  // Mission-pad fields (none in sight) on SDK 2.0/3.0 only: a plain Tello (SDK 1.3) starts at
  // pitch (tello-sdk.md).
  const char* pads = plain() ? "" : "mid:-1;x:-100;y:-100;z:-100;mpry:0,0,0;";
  char buf[320];
  std::snprintf(buf, sizeof buf,
                "%spitch:%d;roll:%d;yaw:%d;vgx:%d;vgy:%d;"
                "vgz:%d;templ:%d;temph:%d;tof:%d;h:%d;bat:%d;baro:%.2f;time:%d;agx:%.2f;"
                "agy:%.2f;agz:%.2f;\r\n",
                pads, iround(pitch * deg), iround(roll * deg), yaw, vgx, vgy, vgz, templ, templ + 3,
                tof, h, iround(std::floor(battery_)), baro, iround(std::floor(b.motor_time_s)),
                ag.x(), ag.y(), ag.z());
  return buf;
}

}  // namespace skein::sim
