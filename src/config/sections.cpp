// The single-section readers: mocap, tello, loop, control (PID gains), safety, control socket,
// flight log. Not control-loop safe (allocates).
#include "sections.hpp"

#include <arpa/inet.h>

#include <cmath>

#include "skein/core/pid.hpp"

namespace skein::config::detail {

namespace {

bool ipv4_bytes(const std::string& s, unsigned char out[4]) noexcept {
  in_addr a{};
  if (inet_pton(AF_INET, s.c_str(), &a) != 1) return false;
  const auto* b = reinterpret_cast<const unsigned char*>(&a.s_addr);
  for (int i = 0; i < 4; ++i) out[i] = b[i];
  return true;
}

}  // namespace

bool is_plain_name(const std::string& s) noexcept {
  if (s.empty() || s.size() > 64) return false;
  for (char ch : s) {
    const bool ok = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') ||
                    (ch >= '0' && ch <= '9') || ch == '_' || ch == '-';
    if (!ok) return false;
  }
  return true;
}

bool is_unicast_ipv4(const std::string& s) noexcept {
  unsigned char b[4];
  if (!ipv4_bytes(s, b)) return false;
  const bool zero = b[0] == 0 && b[1] == 0 && b[2] == 0 && b[3] == 0;
  const bool bcast = b[0] == 255 && b[1] == 255 && b[2] == 255 && b[3] == 255;
  return !zero && !bcast && !(b[0] >= 224 && b[0] <= 239);
}

bool is_multicast_ipv4(const std::string& s) noexcept {
  unsigned char b[4];
  return ipv4_bytes(s, b) && b[0] >= 224 && b[0] <= 239;
}

void read_mocap(Reader& r, const YAML::Node& n, MocapConfig& m) {
  const std::string p = "mocap";
  if (!r.check_map(n, p,
                   {"protocol", "server_ip", "local_ip", "command_port", "data_port", "vrpn_port",
                    "multicast", "multicast_group", "multicast_interface", "rate_hz", "up_axis"}))
    return;
  r.get_enum(n, p, "protocol", m.protocol,
             {{"natnet", MocapProtocol::natnet}, {"vrpn", MocapProtocol::vrpn}});
  if (r.get_ipv4(n, p, "server_ip", m.server_ip) && !is_unicast_ipv4(m.server_ip))
    r.error(Reader::child(n, "server_ip"), join_path(p, "server_ip"),
            "must be the server's unicast address (got " + m.server_ip + ")");
  r.get_ipv4(n, p, "local_ip", m.local_ip);
  r.get_port(n, p, "command_port", m.command_port);
  r.get_port(n, p, "data_port", m.data_port);
  r.get_port(n, p, "vrpn_port", m.vrpn_port);
  r.get_bool(n, p, "multicast", m.multicast);
  if (r.get_ipv4(n, p, "multicast_group", m.multicast_group) &&
      !is_multicast_ipv4(m.multicast_group))
    r.error(Reader::child(n, "multicast_group"), join_path(p, "multicast_group"),
            "must be an IPv4 multicast address in 224.0.0.0/4 (got " + m.multicast_group + ")");
  std::string iface;
  if (r.get_string(n, p, "multicast_interface", iface, false, false)) {
    if (!iface.empty() && !is_ipv4(iface))
      r.error(Reader::child(n, "multicast_interface"), join_path(p, "multicast_interface"),
              "must be empty or the IPv4 address of a local interface (got '" + iface + "')");
    else
      m.multicast_interface = iface;
  }
  r.get_double(n, p, "rate_hz", m.rate_hz, Range::open_closed(0, 10000));
  r.get_enum(n, p, "up_axis", m.up_axis, {{"z", core::UpAxis::Z}, {"y", core::UpAxis::Y}});
}

void read_tello(Reader& r, const YAML::Node& n, TelloConfig& t) {
  const std::string p = "tello";
  if (!r.check_map(n, p,
                   {"local_ip", "command_local_port", "state_port", "drone_port",
                    "command_timeout_s", "takeoff_timeout_s", "retries", "keepalive_s"}))
    return;
  r.get_ipv4(n, p, "local_ip", t.local_ip);
  r.get_port(n, p, "command_local_port", t.command_local_port);
  r.get_port(n, p, "state_port", t.state_port);
  r.get_port(n, p, "drone_port", t.drone_port);
  r.get_double(n, p, "command_timeout_s", t.command_timeout_s, Range::open_closed(0, 60));
  r.get_double(n, p, "takeoff_timeout_s", t.takeoff_timeout_s, Range::open_closed(0, 120));
  r.get_int(n, p, "retries", t.retries, Range::closed(0, 10));
  r.get_double(n, p, "keepalive_s", t.keepalive_s, Range::open(0, 15));
  if (t.command_local_port == t.state_port)
    r.error(Reader::has(n, "state_port") ? Reader::child(n, "state_port") : n,
            join_path(p, "state_port"),
            "must differ from command_local_port (both are bound on local_ip; got " +
                std::to_string(t.state_port) + " for both)");
}

void read_loop(Reader& r, const YAML::Node& n, const MocapConfig& mocap, LoopConfig& l) {
  const std::string p = "loop";
  if (!r.check_map(n, p, {"rate_hz", "align_to_mocap", "sched_fifo", "priority"})) return;
  r.get_double(n, p, "rate_hz", l.rate_hz, Range::open_closed(0, 1000));
  r.get_bool(n, p, "align_to_mocap", l.align_to_mocap);
  r.get_bool(n, p, "sched_fifo", l.sched_fifo);
  r.get_int(n, p, "priority", l.priority, Range::closed(1, 99));
  if (l.align_to_mocap && l.rate_hz > mocap.rate_hz)
    r.error(Reader::has(n, "rate_hz") ? Reader::child(n, "rate_hz") : n, join_path(p, "rate_hz"),
            "must not exceed mocap.rate_hz (" + format_number(mocap.rate_hz) +
                ") when align_to_mocap is on (got " + format_number(l.rate_hz) + ")");
}

namespace {

void read_gains(Reader& r, const YAML::Node& parent, const std::string& parent_path,
                std::string_view axis, const LoopConfig& loop, core::PidGains& g) {
  const YAML::Node n = Reader::child(parent, axis);
  const std::string p = join_path(parent_path, axis);
  if (!n.IsDefined()) {
    r.error(parent, p, "required key '" + std::string(axis) + "' is missing (gains per axis)");
    return;
  }
  if (!r.check_map(
          n, p,
          {"kp", "ki", "kd", "u_max", "nu", "e_max", "i_max", "kb", "d_cutoff_hz", "anti_windup"},
          true))
    return;
  const std::size_t before = r.errors().size();
  r.get_double(n, p, "kp", g.kp, Range::non_negative(), true);
  r.get_double(n, p, "ki", g.ki, Range::non_negative());
  r.get_double(n, p, "kd", g.kd, Range::non_negative());
  r.get_double(n, p, "u_max", g.u_max, Range::open_closed(0, 100));
  r.get_double(n, p, "nu", g.nu, Range::open(0, 1));
  r.get_double(n, p, "e_max", g.e_max, Range::non_negative());
  r.get_double(n, p, "i_max", g.i_max, Range::non_negative());
  r.get_double(n, p, "kb", g.kb, Range::non_negative());
  if (r.get_double(n, p, "d_cutoff_hz", g.d_cutoff_hz, Range::non_negative()) &&
      g.d_cutoff_hz >= loop.rate_hz / 2)
    r.error(Reader::child(n, "d_cutoff_hz"), join_path(p, "d_cutoff_hz"),
            "must be below half the loop rate (" + format_number(loop.rate_hz / 2) + " Hz; got " +
                format_number(g.d_cutoff_hz) + ")");
  std::string aw;
  if (r.get_string(n, p, "anti_windup", aw)) {
    if (auto a = core::anti_windup_from_string(aw)) {
      g.anti_windup = *a;
    } else {
      std::string names;
      for (core::AntiWindup k : core::kAllAntiWindup)
        names += (names.empty() ? "" : "|") + std::string(core::to_string(k));
      r.error(Reader::child(n, "anti_windup"), join_path(p, "anti_windup"),
              "must be one of " + names + " (got '" + aw + "')");
    }
  }
  // core's own rule set, in case it knows a rule the per-key checks above do not.
  if (r.errors().size() == before) {
    const std::string bad = core::check_gains(g);
    if (!bad.empty()) r.error(n, p, bad);
  }
}

}  // namespace

void read_control(Reader& r, const YAML::Node& n, const LoopConfig& loop, ControlConfig& c) {
  const std::string p = "control";
  if (!r.check_map(n, p,
                   {"xy", "z", "yaw", "leader_feedforward", "feedforward_gain",
                    "takeoff_altitude_m", "transition_s", "transition_max_speed_mps", "form_up_s"},
                   true))
    return;
  read_gains(r, n, p, "xy", loop, c.xy);
  read_gains(r, n, p, "z", loop, c.z);
  read_gains(r, n, p, "yaw", loop, c.yaw);
  r.get_bool(n, p, "leader_feedforward", c.leader_feedforward);
  r.get_double(n, p, "feedforward_gain", c.feedforward_gain, Range::non_negative());
  r.get_double(n, p, "takeoff_altitude_m", c.takeoff_altitude_m, Range::open_closed(0, 10));
  r.get_double(n, p, "transition_s", c.transition_s, Range::open_closed(0, 600));
  r.get_double(n, p, "transition_max_speed_mps", c.transition_max_speed_mps,
               Range::open_closed(0, 10));
  r.get_double(n, p, "form_up_s", c.form_up_s, Range::closed(0, 600));
}

void read_safety(Reader& r, const YAML::Node& n, SafetyConfig& s) {
  const std::string p = "safety";
  if (!r.check_map(n, p,
                   {"mocap_hover_timeout_s", "mocap_land_timeout_s", "leader_hold_timeout_s",
                    "leader_land_timeout_s", "geofence_min", "geofence_max", "geofence_lookahead_s",
                    "min_separation_m", "battery_floor_pct", "max_speed_mps", "max_tilt_deg",
                    "link_timeout_s"}))
    return;
  const Range t = Range::open_closed(0, 60);
  const bool hover = r.get_double(n, p, "mocap_hover_timeout_s", s.mocap_hover_timeout_s, t);
  const bool land = r.get_double(n, p, "mocap_land_timeout_s", s.mocap_land_timeout_s, t);
  if ((hover || land) && s.mocap_hover_timeout_s >= s.mocap_land_timeout_s)
    r.error(Reader::child(n, land ? "mocap_land_timeout_s" : "mocap_hover_timeout_s"),
            join_path(p, land ? "mocap_land_timeout_s" : "mocap_hover_timeout_s"),
            "mocap_hover_timeout_s (" + format_number(s.mocap_hover_timeout_s) +
                ") must be less than mocap_land_timeout_s (" +
                format_number(s.mocap_land_timeout_s) + ")");
  const bool hold = r.get_double(n, p, "leader_hold_timeout_s", s.leader_hold_timeout_s, t);
  const bool lland = r.get_double(n, p, "leader_land_timeout_s", s.leader_land_timeout_s, t);
  if ((hold || lland) && s.leader_hold_timeout_s >= s.leader_land_timeout_s)
    r.error(Reader::child(n, lland ? "leader_land_timeout_s" : "leader_hold_timeout_s"),
            join_path(p, lland ? "leader_land_timeout_s" : "leader_hold_timeout_s"),
            "leader_hold_timeout_s (" + format_number(s.leader_hold_timeout_s) +
                ") must be less than leader_land_timeout_s (" +
                format_number(s.leader_land_timeout_s) + ")");
  const bool gmin = r.get_vec3(n, p, "geofence_min", s.geofence_min, Range::closed(-1000, 1000));
  const bool gmax = r.get_vec3(n, p, "geofence_max", s.geofence_max, Range::closed(-1000, 1000));
  if (gmin || gmax) {
    static const char* axes[] = {"x", "y", "z"};
    for (int i = 0; i < 3; ++i)
      if (!(s.geofence_min[i] < s.geofence_max[i]))
        r.error(Reader::child(n, gmax ? "geofence_max" : "geofence_min"),
                join_path(p, gmax ? "geofence_max" : "geofence_min"),
                std::string("geofence_min.") + axes[i] + " (" + format_number(s.geofence_min[i]) +
                    ") must be less than geofence_max." + axes[i] + " (" +
                    format_number(s.geofence_max[i]) + ")");
  }
  r.get_double(n, p, "geofence_lookahead_s", s.geofence_lookahead_s, Range::closed(0, 10));
  r.get_double(n, p, "min_separation_m", s.min_separation_m, Range::open_closed(0, 10));
  r.get_double(n, p, "battery_floor_pct", s.battery_floor_pct, Range::closed(0, 100));
  r.get_double(n, p, "max_speed_mps", s.max_speed_mps, Range::open_closed(0, 50));
  r.get_degrees(n, p, "max_tilt_deg", s.max_tilt_rad, Range::open_closed(0, 90));
  r.get_double(n, p, "link_timeout_s", s.link_timeout_s, t);
}

void read_control_socket(Reader& r, const YAML::Node& n, ControlSocketConfig& s) {
  const std::string p = "control_socket";
  if (!r.check_map(n, p, {"path", "group"})) return;
  std::string path;
  if (r.get_string(n, p, "path", path)) {
    const YAML::Node v = Reader::child(n, "path");
    if (path.front() != '/')
      r.error(v, join_path(p, "path"), "must be an absolute path (got '" + path + "')");
    else if (path.size() > 107)  // sockaddr_un::sun_path is 108 bytes with the terminator
      r.error(v, join_path(p, "path"),
              "is " + std::to_string(path.size()) + " bytes; a Unix socket path holds at most 107");
    else
      s.path = path;
  }
  std::string group;
  if (r.get_string(n, p, "group", group, false, false)) {
    if (!group.empty() && !is_plain_name(group))
      r.error(Reader::child(n, "group"), join_path(p, "group"),
              "must be a group name (letters, digits, '_', '-'; got '" + group + "')");
    else
      s.group = group;
  }
}

void read_flight_log(Reader& r, const YAML::Node& n, FlightLogConfig& f) {
  const std::string p = "flight_log";
  if (!r.check_map(n, p, {"enabled", "directory"})) return;
  r.get_bool(n, p, "enabled", f.enabled);
  r.get_string(n, p, "directory", f.directory);
}

}  // namespace skein::config::detail
