#include "skein/sim/sim_config.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <stdexcept>

#include "skein/config/loader.hpp"
#include "skein/core/limits.hpp"
#include "skein/sim/faults.hpp"

namespace skein::sim {

namespace {

using config::Range;
using config::Reader;

void fail_if_errors(Reader& r) {
  if (!r.ok()) throw std::runtime_error(config::format_errors(r.errors()));
}

/// sim.tello.*: the realistic firmware's knobs.
// sim.natnet: {ids: [11, 12, 13] | shuffle}. The count is checked against the drones where the
// ids are used (sim::streaming_ids), since this section is parsed without them.
void parse_natnet(Reader& r, const YAML::Node& n, SimSettings& s) {
  const std::string p = "sim.natnet";
  if (!r.check_map(n, p, {"ids"}) || !Reader::has(n, "ids")) return;
  const YAML::Node ids = Reader::child(n, "ids");
  if (ids.IsScalar()) {
    if (ids.Scalar() == "shuffle")
      s.natnet_shuffle = true;
    else
      r.error(ids, p + ".ids",
              "must be a list of streaming ids or 'shuffle' (got '" + ids.Scalar() + "')");
    return;
  }
  if (!r.check_sequence(ids, p + ".ids", core::kMaxDrones)) return;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    int v = -1;
    try {
      v = ids[i].as<int>();
    } catch (const YAML::Exception&) {
      v = -1;
    }
    if (v < 0)
      r.error(ids[i], p + ".ids[" + std::to_string(i) + "]",
              "must be a non-negative integer streaming id");
    else if (std::find(s.natnet_ids.begin(), s.natnet_ids.end(), v) != s.natnet_ids.end())
      r.error(ids[i], p + ".ids[" + std::to_string(i) + "]",
              "duplicate streaming id " + std::to_string(v));
    s.natnet_ids.push_back(v);
  }
}

void parse_tello(Reader& r, const YAML::Node& t, TelloParams& p) {
  const std::string tp = "sim.tello";
  if (!r.check_map(t, tp,
                   {"takeoff_min_s", "takeoff_max_s", "reply_latency_s", "reply_jitter_s",
                    "rapid_window_s", "rapid_drop_p", "move_error_m", "faults"}))
    return;
  r.get_double(t, tp, "takeoff_min_s", p.takeoff_min_s, Range::closed(0, 60));
  r.get_double(t, tp, "takeoff_max_s", p.takeoff_max_s, Range::closed(0, 60));
  r.get_double(t, tp, "reply_latency_s", p.reply_latency_s, Range::closed(0, 2));
  r.get_double(t, tp, "reply_jitter_s", p.reply_jitter_s, Range::closed(0, 1));
  r.get_double(t, tp, "rapid_window_s", p.rapid_window_s, Range::closed(0, 2));
  r.get_double(t, tp, "rapid_drop_p", p.rapid_drop_p, Range::closed(0, 1));
  r.get_double(t, tp, "move_error_m", p.move_error_m, Range::closed(0, 0.5));
  if (p.takeoff_max_s < p.takeoff_min_s) r.error(t, tp, "takeoff_max_s must be >= takeoff_min_s");
  const YAML::Node f = Reader::child(t, "faults");
  const std::string fp = "sim.tello.faults";
  FirmwareFaults& k = p.faults;
  if (r.check_map(
          f, fp, {"garbage", "error", "motor_stop", "not_joystick", "no_valid_imu", "auto_land"})) {
    r.get_double(f, fp, "garbage", k.garbage, Range::closed(0, 1));
    r.get_double(f, fp, "error", k.error, Range::closed(0, 1));
    r.get_double(f, fp, "motor_stop", k.motor_stop, Range::closed(0, 1));
    r.get_double(f, fp, "not_joystick", k.not_joystick, Range::closed(0, 1));
    r.get_double(f, fp, "no_valid_imu", k.no_valid_imu, Range::closed(0, 1));
    r.get_double(f, fp, "auto_land", k.auto_land, Range::closed(0, 1));
  }
}

/// `key: [min, max]` of two numbers, each in `range`, min <= max. Absent: out unchanged.
void get_interval(Reader& r, const YAML::Node& map, const std::string& path, std::string_view key,
                  double& lo, double& hi, Range range) {
  if (!Reader::has(map, key)) return;
  const YAML::Node n = Reader::child(map, key);
  const std::string kp = config::join_path(path, key);
  if (!n.IsSequence() || n.size() != 2) {
    r.error(n, kp, "expected [min, max]");
    return;
  }
  double v[2] = {0, 0};
  for (std::size_t i = 0; i < 2; ++i) {
    bool ok = n[i].IsScalar();
    try {
      if (ok) v[i] = n[i].as<double>();
    } catch (const YAML::Exception&) {
      ok = false;
    }
    if (!ok || !range.contains(v[i])) {
      r.error(n[i], config::index_path(kp, i), "must be a number " + range.describe());
      return;
    }
  }
  if (v[0] > v[1]) {
    r.error(n, kp,
            "min must be <= max (got [" + config::format_number(v[0]) + ", " +
                config::format_number(v[1]) + "])");
    return;
  }
  lo = v[0];
  hi = v[1];
}

// sim.dynamics.spread: {seed, k_pct, tau_s: [min, max], delay_s: [min, max]}; present = on.
void parse_spread(Reader& r, const YAML::Node& dyn, SimSettings& s) {
  DynamicsSpread& sp = s.spread;
  sp.seed = s.seed;
  if (!Reader::has(dyn, "spread")) return;
  const YAML::Node n = Reader::child(dyn, "spread");
  const std::string p = "sim.dynamics.spread";
  if (!r.check_map(n, p, {"seed", "k_pct", "tau_s", "delay_s"})) return;
  sp.enabled = true;
  int seed = static_cast<int>(s.seed);
  if (r.get_int(n, p, "seed", seed, Range::non_negative()))
    sp.seed = static_cast<std::uint64_t>(seed);
  r.get_double(n, p, "k_pct", sp.k_pct, Range::closed(0, 90));
  get_interval(r, n, p, "tau_s", sp.tau_min_s, sp.tau_max_s, Range::positive());
  get_interval(r, n, p, "delay_s", sp.delay_min_s, sp.delay_max_s, Range::closed(0, 1));
}

// sim.access_point: {drone: ip}, sim.plain_tello: [drone]. Names are checked against the drones by
// load_sim_config (check_drone_names).
void parse_drone_lists(Reader& r, const YAML::Node& sim, SimSettings& s) {
  if (Reader::has(sim, "access_point")) {
    const YAML::Node ap = Reader::child(sim, "access_point");
    const std::string p = "sim.access_point";
    if (!ap.IsMap()) {
      r.error(ap, p, "must be a map {drone: ip} (e.g. {uav2: 127.0.0.60})");
    } else {
      for (const auto& kv : ap) {
        const std::string name = kv.first.as<std::string>();
        const std::string kp = p + "." + name;
        std::string ip;
        if (!r.as_string(kv.second, kp, ip)) continue;
        if (!is_loopback_ipv4(ip)) {
          r.error(kv.second, kp, "'" + ip + "' is not a loopback IPv4 address (127.x.y.z)");
          continue;
        }
        for (const auto& o : s.access_point)
          if (o.ip == ip) r.error(kv.second, kp, "address " + ip + " is also " + o.drone + "'s");
        s.access_point.push_back({name, ip, kv.first.Mark()});
      }
    }
  }
  if (Reader::has(sim, "plain_tello")) {
    const YAML::Node pl = Reader::child(sim, "plain_tello");
    const std::string p = "sim.plain_tello";
    if (!r.check_sequence(pl, p, core::kMaxDrones)) return;
    for (std::size_t i = 0; i < pl.size(); ++i) {
      std::string name;
      if (r.as_string(pl[i], config::index_path(p, i), name))
        s.plain_tello.push_back({name, "", pl[i].Mark()});
    }
  }
}

// Every drone has an ip (the sim binds it); names in the sim section are drones of the lab; an
// access-point address is no drone's station address.
void check_drones(Reader& r, const YAML::Node& root, const SimConfig& c) {
  const YAML::Node drones = Reader::child(root, "drones");
  for (std::size_t i = 0; i < c.lab.drones.size(); ++i) {
    const auto& d = c.lab.drones[i];
    if (!d.ip.empty()) continue;
    const YAML::Node at = drones && drones.IsSequence() && i < drones.size() ? drones[i] : root;
    r.error(at, config::index_path("drones", i) + ".ip",
            "skein-sim needs every drone's address (" + d.name +
                " has only a serial: name drones by serial in the daemon's config, not the sim's)");
  }
  auto known = [&](const NamedDrone& n, const char* key) {
    if (c.lab.drone_index(n.drone) >= 0) return true;
    r.error(n.mark, std::string("sim.") + key + "." + n.drone, "no drone named '" + n.drone + "'");
    return false;
  };
  for (const auto& n : c.sim.access_point) {
    if (!known(n, "access_point")) continue;
    for (const auto& d : c.lab.drones)
      if (d.ip == n.ip)
        r.error(n.mark, "sim.access_point." + n.drone,
                "address " + n.ip + " is drone " + d.name + "'s station address");
  }
  for (const auto& n : c.sim.plain_tello) known(n, "plain_tello");
}

}  // namespace

void parse_endpoint(const std::string& text, std::string& ip, int& port) {
  const auto colon = text.rfind(':');
  if (colon == std::string::npos)
    throw std::invalid_argument("endpoint '" + text + "' must be IPV4:PORT");
  const std::string host = text.substr(0, colon), p = text.substr(colon + 1);
  if (!config::is_ipv4(host))
    throw std::invalid_argument("endpoint '" + text + "': '" + host + "' is not an IPv4 address");
  std::size_t used = 0;
  int v = 0;
  try {
    v = std::stoi(p, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != p.size() || v < 1 || v > 65535)
    throw std::invalid_argument("endpoint '" + text + "': port must be in [1, 65535]");
  ip = host;
  port = v;
}

SimSettings parse_sim_settings(const YAML::Node& sim, const std::string& file,
                               core::UpAxis lab_up_axis) {
  SimSettings s;
  s.up_axis = lab_up_axis;
  if (!sim || sim.IsNull()) return s;
  Reader r(file);
  const std::string p = "sim";
  if (!r.check_map(sim, p, {"physics_hz",      "state_hz",        "auto_land_s",
                            "up_axis",         "natnet_version",  "ground_truth",
                            "truth_file",      "scenario",        "control",
                            "reboot_silent_s", "start_spacing_m", "seed",
                            "mocap_latency_s", "noise",           "battery",
                            "dynamics",        "firmware",        "vrpn",
                            "natnet",          "tello",           "access_point",
                            "plain_tello"})) {
    fail_if_errors(r);
  }
  r.get_double(sim, p, "physics_hz", s.physics_hz, Range::closed(10, 2000));
  r.get_double(sim, p, "state_hz", s.state_hz, Range::open_closed(0, 100));
  r.get_double(sim, p, "auto_land_s", s.tello.auto_land_s, Range::positive());
  r.get_enum(sim, p, "up_axis", s.up_axis, {{"z", core::UpAxis::Z}, {"y", core::UpAxis::Y}});
  if (Reader::has(sim, "natnet_version")) {
    std::string v;
    if (r.get_string(sim, p, "natnet_version", v)) {
      if (v == "3.0" || v == "3.1" || v == "4.0" || v == "4.1")
        s.natnet_version = v;
      else
        r.error(Reader::child(sim, "natnet_version"), "sim.natnet_version",
                "must be one of 3.0|3.1|4.0|4.1 (got '" + v + "')");
    }
  }
  r.get_string(sim, p, "ground_truth", s.ground_truth, false, false);
  r.get_string(sim, p, "truth_file", s.truth_file, false, false);
  r.get_string(sim, p, "scenario", s.scenario, false, false);
  if (Reader::has(sim, "control")) {
    std::string ep;
    if (r.get_string(sim, p, "control", ep)) {
      try {
        parse_endpoint(ep, s.control_ip, s.control_port);
      } catch (const std::invalid_argument& e) {
        r.error(Reader::child(sim, "control"), "sim.control", e.what());
      }
    }
  }
  r.get_double(sim, p, "reboot_silent_s", s.reboot_silent_s, Range::non_negative());
  r.get_double(sim, p, "start_spacing_m", s.start_spacing_m, Range::positive());
  int seed = static_cast<int>(s.seed);
  if (r.get_int(sim, p, "seed", seed, Range::non_negative()))
    s.seed = static_cast<std::uint32_t>(seed);
  r.get_double(sim, p, "mocap_latency_s", s.mocap_latency_s, Range::closed(0, 1));

  parse_natnet(r, Reader::child(sim, "natnet"), s);
  parse_drone_lists(r, sim, s);
  const YAML::Node vrpn = Reader::child(sim, "vrpn");
  if (r.check_map(vrpn, "sim.vrpn", {"answer_pings"}))
    r.get_bool(vrpn, "sim.vrpn", "answer_pings", s.vrpn_answer_pings);
  const YAML::Node noise = Reader::child(sim, "noise");
  if (r.check_map(noise, "sim.noise", {"position_m", "orientation_rad"})) {
    r.get_double(noise, "sim.noise", "position_m", s.noise_position_m, Range::closed(0, 0.1));
    r.get_double(noise, "sim.noise", "orientation_rad", s.noise_orientation_rad,
                 Range::closed(0, 0.2));
  }
  const YAML::Node bat = Reader::child(sim, "battery");
  if (r.check_map(bat, "sim.battery", {"start_pct", "drain_pct_per_s", "floor_pct"})) {
    r.get_double(bat, "sim.battery", "start_pct", s.tello.battery_start_pct, Range::closed(0, 100));
    r.get_double(bat, "sim.battery", "drain_pct_per_s", s.tello.battery_drain_pct_per_s,
                 Range::non_negative());
    r.get_double(bat, "sim.battery", "floor_pct", s.tello.battery_floor_pct, Range::closed(0, 100));
  }
  r.get_enum(sim, p, "firmware", s.tello.firmware,
             {{"realistic", Firmware::realistic}, {"ideal", Firmware::ideal}});
  parse_tello(r, Reader::child(sim, "tello"), s.tello);
  s.tello.seed = s.seed;
  s.tello.reboot_silent_s = s.reboot_silent_s;
  const YAML::Node dyn = Reader::child(sim, "dynamics");
  const std::string dp = "sim.dynamics";
  Dynamics& d = s.dynamics;
  if (r.check_map(dyn, dp,
                  {"full_stick_xy_mps", "full_stick_z_mps", "full_stick_yaw_rps", "tau_xy_s",
                   "tau_z_s", "tau_yaw_s", "max_acc_xy", "max_acc_z", "delay_s", "takeoff_alt_m",
                   "takeoff_spinup_s", "takeoff_climb_mps", "land_mps", "downwash_radius_m",
                   "downwash_height_m", "downwash_acc", "spread"})) {
    r.get_double(dyn, dp, "full_stick_xy_mps", d.full_stick_xy_mps, Range::positive());
    r.get_double(dyn, dp, "full_stick_z_mps", d.full_stick_z_mps, Range::positive());
    r.get_double(dyn, dp, "full_stick_yaw_rps", d.full_stick_yaw_rps, Range::positive());
    r.get_double(dyn, dp, "tau_xy_s", d.tau_xy_s, Range::positive());
    r.get_double(dyn, dp, "tau_z_s", d.tau_z_s, Range::positive());
    r.get_double(dyn, dp, "tau_yaw_s", d.tau_yaw_s, Range::positive());
    r.get_double(dyn, dp, "max_acc_xy", d.max_acc_xy, Range::positive());
    r.get_double(dyn, dp, "max_acc_z", d.max_acc_z, Range::positive());
    r.get_double(dyn, dp, "delay_s", d.delay_s, Range::closed(0, 2));
    r.get_double(dyn, dp, "takeoff_alt_m", d.takeoff_alt_m, Range::open_closed(0, 3));
    r.get_double(dyn, dp, "takeoff_spinup_s", d.takeoff_spinup_s, Range::non_negative());
    r.get_double(dyn, dp, "takeoff_climb_mps", d.takeoff_climb_mps, Range::positive());
    r.get_double(dyn, dp, "land_mps", d.land_mps, Range::positive());
    r.get_double(dyn, dp, "downwash_radius_m", d.downwash_radius_m, Range::non_negative());
    r.get_double(dyn, dp, "downwash_height_m", d.downwash_height_m, Range::non_negative());
    r.get_double(dyn, dp, "downwash_acc", d.downwash_acc, Range::non_negative());
    parse_spread(r, dyn, s);
  }
  if (s.tello.battery_floor_pct >= s.tello.battery_start_pct && s.tello.battery_start_pct > 0 &&
      Reader::has(sim, "battery"))
    r.error(bat, "sim.battery", "floor_pct must be below start_pct");
  fail_if_errors(r);
  return s;
}

SimConfig load_sim_config(const std::string& path) {
  config::LoadResult res = config::load_config_file(path);
  if (!res.ok()) throw std::runtime_error(config::format_errors(res.errors));
  SimConfig c;
  c.lab = std::move(*res.config);
  // The lab loader accepted the file (one document, valid YAML, within its size limit) and keeps
  // no YAML; the `sim:` section is read here, from the same file.
  const YAML::Node root = YAML::LoadFile(path);
  c.sim = parse_sim_settings(Reader::child(root, "sim"), path, c.lab.mocap.up_axis);
  Reader r(path);
  check_drones(r, root, c);
  fail_if_errors(r);
  return c;
}

std::string lab_drone_ip(int n) {
  constexpr int kPerNet = 240, kFirstHost = 11;
  if (n < 1 || n > static_cast<int>(core::kMaxDrones))
    throw std::invalid_argument("drone number " + std::to_string(n) + " is not in [1, " +
                                std::to_string(core::kMaxDrones) + "]");
  const int k = n - 1;
  return "127.0." + std::to_string(k / kPerNet) + "." + std::to_string(kFirstHost + k % kPerNet);
}

std::string drones_json(const config::Config& lab) {
  nlohmann::json out = nlohmann::json::array();
  for (const config::DroneConfig& d : lab.drones)
    out.push_back({{"name", d.name},
                   {"ip", d.ip},
                   {"serial", d.serial},
                   {"body_id", d.body_id},
                   {"body_name", d.body_name}});
  return out.dump();
}

void set_drone_count(config::Config& lab, int n) {
  if (n < 1 || n > static_cast<int>(core::kMaxDrones))
    throw std::invalid_argument("--drones must be in [1, " + std::to_string(core::kMaxDrones) +
                                "]");
  lab.drones.clear();
  for (int i = 1; i <= n; ++i) {
    config::DroneConfig d;
    d.name = "uav" + std::to_string(i);
    d.ip = lab_drone_ip(i);
    d.body_id = i;
    d.body_name = d.name;
    lab.drones.push_back(d);
  }
  if (lab.drone_index(lab.leader) < 0) lab.leader = "uav1";
}

}  // namespace skein::sim
