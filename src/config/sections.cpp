// The single-section readers: mocap, tello, loop, control (PID gains), safety, preflight,
// control socket, flight log. Not control-loop safe (allocates).
#include "sections.hpp"
#include "skein/tello/cidr.hpp"

#include <arpa/inet.h>
#include <unistd.h>

#include <cmath>

#include "skein/config/names.hpp"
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

// ---- mocap ----------------------------------------------------------------------------------

const Fields<MocapConfig>& mocap_fields() {
  using M = MocapConfig;
  static const Fields<M> fields = {
      choice("protocol", &M::protocol, kMocapProtocolNames),
      ipv4("server_ip", &M::server_ip)
          .with_rule(
              [](Reader& r, const YAML::Node& n, const std::string& p, M& m, const Reads& got) {
                if (got("server_ip") && !is_unicast_ipv4(m.server_ip))
                  r.error(Reader::child(n, "server_ip"), join_path(p, "server_ip"),
                          "must be the server's unicast address (got " + m.server_ip + ")");
              }),
      ipv4("local_ip", &M::local_ip),
      port("command_port", &M::command_port),
      port("data_port", &M::data_port),
      port("vrpn_port", &M::vrpn_port),
      flag("multicast", &M::multicast),
      ipv4("multicast_group", &M::multicast_group)
          .with_rule(
              [](Reader& r, const YAML::Node& n, const std::string& p, M& m, const Reads& got) {
                if (got("multicast_group") && !is_multicast_ipv4(m.multicast_group))
                  r.error(Reader::child(n, "multicast_group"), join_path(p, "multicast_group"),
                          "must be an IPv4 multicast address in 224.0.0.0/4 (got " +
                              m.multicast_group + ")");
              }),
      custom<M>("multicast_interface",
                [](Reader& r, const YAML::Node& n, const std::string& p, M& m) {
                  std::string iface;
                  if (!r.get_string(n, p, "multicast_interface", iface, false, false)) return false;
                  if (!iface.empty() && !is_ipv4(iface)) {
                    r.error(Reader::child(n, "multicast_interface"),
                            join_path(p, "multicast_interface"),
                            "must be empty or the IPv4 address of a local interface (got '" +
                                iface + "')");
                    return false;
                  }
                  m.multicast_interface = iface;
                  return true;
                }),
      number("rate_hz", &M::rate_hz, Range::open_closed(0, 10000)),
      choice("up_axis", &M::up_axis, kUpAxisNames),
  };
  return fields;
}

void read_mocap(Reader& r, const YAML::Node& n, MocapConfig& m) {
  read_fields(r, n, "mocap", mocap_fields(), m);
}

// ---- tello ----------------------------------------------------------------------------------

const Fields<TelloConfig>& tello_fields() {
  using T = TelloConfig;
  static const Fields<T> fields = {
      ipv4("local_ip", &T::local_ip),
      port("command_local_port", &T::command_local_port),
      port("state_port", &T::state_port),
      port("drone_port", &T::drone_port),
      number("command_timeout_s", &T::command_timeout_s, Range::open_closed(0, 60)),
      number("takeoff_timeout_s", &T::takeoff_timeout_s, Range::open_closed(0, 120)),
      integer("retries", &T::retries, Range::closed(0, 10)),
      number("keepalive_s", &T::keepalive_s, Range::open(0, 15)),
      number("discovery_interval_s", &T::discovery_interval_s, Range::closed(1, 3600)),
      custom<T>("discovery",
                [](Reader& r, const YAML::Node& n, const std::string& p, T& t) {
                  const YAML::Node list = Reader::child(n, "discovery");
                  const std::string lp = join_path(p, "discovery");
                  if (!r.check_sequence(list, lp, 64)) return false;
                  bool ok = true;
                  for (std::size_t i = 0; i < list.size(); ++i) {
                    std::string error;
                    const bool scalar = list[i].IsScalar();
                    const std::string text = scalar ? list[i].Scalar() : std::string();
                    if (!scalar || !tello::parse_cidr(text, error)) {
                      r.error(list[i], index_path(lp, i),
                              scalar ? error : "expected a subnet such as 192.168.10.0/24");
                      ok = false;
                      continue;
                    }
                    for (const std::string& before : t.discovery)
                      if (before == text) {
                        r.error(list[i], index_path(lp, i), "subnet " + text + " listed twice");
                        ok = false;
                      }
                    t.discovery.push_back(text);
                  }
                  return ok;
                }),
  };
  return fields;
}

void read_tello(Reader& r, const YAML::Node& n, TelloConfig& t) {
  const std::string p = "tello";
  if (!read_fields(r, n, p, tello_fields(), t)) return;
  if (t.command_local_port == t.state_port)
    r.error(Reader::has(n, "state_port") ? Reader::child(n, "state_port") : n,
            join_path(p, "state_port"),
            "must differ from command_local_port (both are bound on local_ip; got " +
                std::to_string(t.state_port) + " for both)");
}

// ---- loop, io -------------------------------------------------------------------------------

int machine_cpus() noexcept {
  const long n = ::sysconf(_SC_NPROCESSORS_CONF);
  return n > 0 ? static_cast<int>(n) : 1;
}

namespace {

/// A thread's CPU (loop.cpu, io.cpu): -1 (not pinned) or one of this machine's CPUs.
template <typename S>
Field<S> cpu_field(std::string_view key, int S::*m) {
  return integer(key, m, Range::at_least(-1))
      .with_rule(
          [key, m](Reader& r, const YAML::Node& n, const std::string& p, S& s, const Reads& got) {
            const int cpus = machine_cpus();
            if (got(key) && s.*m >= cpus)
              r.error(Reader::child(n, key), join_path(p, key),
                      "CPU " + std::to_string(s.*m) + " does not exist on this machine (it has " +
                          std::to_string(cpus) + ": 0.." + std::to_string(cpus - 1) +
                          "; -1 = not pinned)");
          });
}

}  // namespace

const Fields<LoopConfig>& loop_fields() {
  using L = LoopConfig;
  static const Fields<L> fields = {
      number("rate_hz", &L::rate_hz, Range::open_closed(0, 1000)),
      flag("align_to_mocap", &L::align_to_mocap),
      flag("sched_fifo", &L::sched_fifo),
      integer("priority", &L::priority, Range::closed(1, 99)),
      integer("nice", &L::nice, Range::closed(-20, 19)),
      integer("frame_spin_us", &L::frame_spin_us, Range::closed(0, 2000)),
      integer("rc_chunk", &L::rc_chunk, Range::closed(0, 1024)),
      cpu_field("cpu", &L::cpu),
  };
  return fields;
}

const Fields<IoConfig>& io_fields() {
  static const Fields<IoConfig> fields = {cpu_field("cpu", &IoConfig::cpu)};
  return fields;
}

void read_io(Reader& r, const YAML::Node& n, IoConfig& io) {
  read_fields(r, n, "io", io_fields(), io);
}

void read_loop(Reader& r, const YAML::Node& n, const MocapConfig& mocap, LoopConfig& l) {
  const std::string p = "loop";
  if (!read_fields(r, n, p, loop_fields(), l)) return;
  if (l.align_to_mocap && l.rate_hz > mocap.rate_hz)
    r.error(Reader::has(n, "rate_hz") ? Reader::child(n, "rate_hz") : n, join_path(p, "rate_hz"),
            "must not exceed mocap.rate_hz (" + format_number(mocap.rate_hz) +
                ") when align_to_mocap is on (got " + format_number(l.rate_hz) + ")");
}

// ---- control --------------------------------------------------------------------------------

Fields<core::PidGains> gains_fields(const LoopConfig& loop) {
  using G = core::PidGains;
  return {
      number("kp", &G::kp, Range::non_negative(), true),
      number("ki", &G::ki, Range::non_negative()),
      number("kd", &G::kd, Range::non_negative()),
      number("u_max", &G::u_max, Range::open_closed(0, 100)),
      number("nu", &G::nu, Range::open(0, 1)),
      number("e_max", &G::e_max, Range::non_negative()),
      number("i_max", &G::i_max, Range::non_negative()),
      number("kb", &G::kb, Range::non_negative()),
      number("d_cutoff_hz", &G::d_cutoff_hz, Range::non_negative())
          .with_rule([rate_hz = loop.rate_hz](Reader& r, const YAML::Node& n, const std::string& p,
                                              G& g, const Reads& got) {
            if (got("d_cutoff_hz") && g.d_cutoff_hz >= rate_hz / 2)
              r.error(Reader::child(n, "d_cutoff_hz"), join_path(p, "d_cutoff_hz"),
                      "must be below half the loop rate (" + format_number(rate_hz / 2) +
                          " Hz; got " + format_number(g.d_cutoff_hz) + ")");
          }),
      // core/pid.hpp owns these names (anti_windup_from_string / kAllAntiWindup).
      custom<G>("anti_windup",
                [](Reader& r, const YAML::Node& n, const std::string& p, G& g) {
                  std::string aw;
                  if (!r.get_string(n, p, "anti_windup", aw)) return false;
                  if (auto a = core::anti_windup_from_string(aw)) {
                    g.anti_windup = *a;
                    return true;
                  }
                  std::string names;
                  for (core::AntiWindup k : core::kAllAntiWindup)
                    names += (names.empty() ? "" : "|") + std::string(core::to_string(k));
                  r.error(Reader::child(n, "anti_windup"), join_path(p, "anti_windup"),
                          "must be one of " + names + " (got '" + aw + "')");
                  return false;
                }),
  };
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
  const Fields<core::PidGains> fields = gains_fields(loop);
  if (!check_fields(r, n, p, fields, true)) return;
  const std::size_t before = r.errors().size();
  read_checked_fields(r, n, p, fields, g);
  // core's own rule set, in case it knows a rule the per-key checks above do not.
  if (r.errors().size() == before) {
    const std::string bad = core::check_gains(g);
    if (!bad.empty()) r.error(n, p, bad);
  }
}

/// The gains of one axis, a sub-map of control.
Field<ControlConfig> gains(std::string_view axis, core::PidGains ControlConfig::*m,
                           const LoopConfig& loop) {
  return custom<ControlConfig>(axis, [axis, m, &loop](Reader& r, const YAML::Node& n,
                                                      const std::string& p, ControlConfig& c) {
    const std::size_t before = r.errors().size();
    read_gains(r, n, p, axis, loop, c.*m);
    return r.errors().size() == before;
  });
}

}  // namespace

const Fields<core::AxisModel>& axis_model_fields() {
  using A = core::AxisModel;
  static const Fields<A> f = {
      number("k", &A::k, Range::open_closed(0, 1), true),
      number("k_neg", &A::k_neg, Range::closed(0, 1)),
      number("tau_s", &A::tau_s, Range::closed(0, 5)),
      number("delay_s", &A::delay_s, Range::closed(0, 1)),
  };
  return f;
}

const Fields<core::TuningRule>& auto_tuning_fields() {
  using T = core::TuningRule;
  static const Fields<T> f = {
      number("closed_loop_s", &T::closed_loop_s, Range::open_closed(0, 10)),
      number("residual_delay_s", &T::residual_delay_s, Range::closed(0, 1)),
  };
  return f;
}

bool read_drone_model(Reader& r, const YAML::Node& n, const std::string& p, core::DroneModel& m) {
  if (!r.check_map(n, p, {"x", "y", "z", "yaw"})) return false;
  return read_model_axes(r, n, p, m);
}

bool read_model_axes(Reader& r, const YAML::Node& n, const std::string& p, core::DroneModel& m) {
  const std::size_t before = r.errors().size();
  for (core::Axis a : core::kAllAxes) {
    const std::string_view name = core::name_of(core::kAxisNames, a);
    const YAML::Node axis = Reader::child(n, name);
    if (axis.IsDefined()) read_fields(r, axis, join_path(p, name), axis_model_fields(), m.axis(a));
  }
  return r.errors().size() == before;
}

Fields<ControlConfig> control_fields(const LoopConfig& loop) {
  using C = ControlConfig;
  return {
      gains("xy", &C::xy, loop),
      gains("z", &C::z, loop),
      gains("yaw", &C::yaw, loop),
      flag("leader_feedforward", &C::leader_feedforward),
      flag("predictor", &C::predictor),
      choice("tuning", &C::tuning, kTuningModeNames),
      custom<C>("auto_tuning",
                [](Reader& r, const YAML::Node& n, const std::string& p, C& c) {
                  const std::size_t before = r.errors().size();
                  read_fields(r, Reader::child(n, "auto_tuning"), join_path(p, "auto_tuning"),
                              auto_tuning_fields(), c.auto_tuning);
                  return r.errors().size() == before;
                }),
      custom<C>("model",
                [](Reader& r, const YAML::Node& n, const std::string& p, C& c) {
                  return read_drone_model(r, Reader::child(n, "model"), join_path(p, "model"),
                                          c.model);
                }),
      text("calibration", &C::calibration),
      number("takeoff_altitude_m", &C::takeoff_altitude_m, Range::open_closed(0, 10)),
      number("transition_s", &C::transition_s, Range::open_closed(0, 600)),
      number("transition_max_speed_mps", &C::transition_max_speed_mps, Range::open_closed(0, 10)),
      number("form_up_s", &C::form_up_s, Range::closed(0, 600)),
  };
}

void read_control(Reader& r, const YAML::Node& n, const LoopConfig& loop, ControlConfig& c) {
  read_fields(r, n, "control", control_fields(loop), c, true);
}

// ---- safety ---------------------------------------------------------------------------------

namespace {

/// The rule "`lo` must be less than `hi`" between two timeouts, reported at `hi` when it was
/// read, else at `lo` (run after both reads).
Field<SafetyConfig>::ThenFn less_than(std::string_view lo, double SafetyConfig::*lo_m,
                                      std::string_view hi, double SafetyConfig::*hi_m) {
  return
      [=](Reader& r, const YAML::Node& n, const std::string& p, SafetyConfig& s, const Reads& got) {
        const bool has_lo = got(lo), has_hi = got(hi);
        if ((has_lo || has_hi) && s.*lo_m >= s.*hi_m) {
          const std::string_view at = has_hi ? hi : lo;
          r.error(Reader::child(n, at), join_path(p, at),
                  std::string(lo) + " (" + format_number(s.*lo_m) + ") must be less than " +
                      std::string(hi) + " (" + format_number(s.*hi_m) + ")");
        }
      };
}

void geofence_rule(Reader& r, const YAML::Node& n, const std::string& p, SafetyConfig& s,
                   const Reads& got) {
  const bool gmin = got("geofence_min"), gmax = got("geofence_max");
  if (!gmin && !gmax) return;
  static const char* axes[] = {"x", "y", "z"};
  for (int i = 0; i < 3; ++i)
    if (!(s.geofence_min[i] < s.geofence_max[i]))
      r.error(Reader::child(n, gmax ? "geofence_max" : "geofence_min"),
              join_path(p, gmax ? "geofence_max" : "geofence_min"),
              std::string("geofence_min.") + axes[i] + " (" + format_number(s.geofence_min[i]) +
                  ") must be less than geofence_max." + axes[i] + " (" +
                  format_number(s.geofence_max[i]) + ")");
}

}  // namespace

const Fields<SafetyConfig>& safety_fields() {
  using S = SafetyConfig;
  const Range t = Range::open_closed(0, 60);
  const Range g = Range::closed(-1000, 1000);
  static const Fields<S> fields = {
      number("mocap_hover_timeout_s", &S::mocap_hover_timeout_s, t),
      number("mocap_land_timeout_s", &S::mocap_land_timeout_s, t)
          .with_rule(less_than("mocap_hover_timeout_s", &S::mocap_hover_timeout_s,
                               "mocap_land_timeout_s", &S::mocap_land_timeout_s)),
      number("leader_hold_timeout_s", &S::leader_hold_timeout_s, t),
      number("leader_land_timeout_s", &S::leader_land_timeout_s, t)
          .with_rule(less_than("leader_hold_timeout_s", &S::leader_hold_timeout_s,
                               "leader_land_timeout_s", &S::leader_land_timeout_s)),
      vec3("geofence_min", &S::geofence_min, g),
      vec3("geofence_max", &S::geofence_max, g).with_rule(geofence_rule),
      number("geofence_lookahead_s", &S::geofence_lookahead_s, Range::closed(0, 10)),
      number("min_separation_m", &S::min_separation_m, Range::open_closed(0, 10)),
      number("battery_floor_pct", &S::battery_floor_pct, Range::closed(0, 100)),
      number("max_speed_mps", &S::max_speed_mps, Range::open_closed(0, 50)),
      degrees("max_tilt_deg", &S::max_tilt_rad, Range::open_closed(0, 90)),
      number("link_timeout_s", &S::link_timeout_s, t),
  };
  return fields;
}

void read_safety(Reader& r, const YAML::Node& n, SafetyConfig& s) {
  read_fields(r, n, "safety", safety_fields(), s);
}

// ---- flight checks (core/flight_checks.hpp) -------------------------------------------------

const Fields<core::FlightCheckParams>& flight_checks_fields() {
  using F = core::FlightCheckParams;
  const Range len = Range::open_closed(0, 5);  // m
  const Range t = Range::open_closed(0, 60);   // s
  static const Fields<F> fields = {
      flag("staggered_takeoff", &F::staggered_takeoff),
      number("takeoff_rise_m", &F::takeoff_rise_m, len),
      number("identity_timeout_s", &F::identity_timeout_s, t),
      flag("telemetry_check", &F::telemetry_check),
      number("telemetry_window_s", &F::telemetry_window_s, t),
      number("telemetry_max_age_s", &F::telemetry_max_age_s, t),
      number("height_tolerance_m", &F::height_tolerance_m, len),
      number("velocity_tolerance_mps", &F::velocity_tolerance_mps, Range::open_closed(0, 20)),
      number("vg_unit_mps", &F::vg_unit_mps, Range::open_closed(0, 1)),
      number("yaw_rate_tolerance_rad_s", &F::yaw_rate_tolerance_rad_s, Range::open_closed(0, 20)),
      number("yaw_rate_baseline_s", &F::yaw_rate_baseline_s, Range::open_closed(0, 10)),
  };
  return fields;
}

void read_flight_checks(Reader& r, const YAML::Node& n, core::FlightCheckParams& f) {
  read_fields(r, n, "flight_checks", flight_checks_fields(), f);
}

// ---- preflight ------------------------------------------------------------------------------

const Fields<PreflightConfig>& preflight_fields() {
  using P = PreflightConfig;
  static const Fields<P> fields = {
      number("battery_margin_pct", &P::battery_margin_pct, Range::closed(0, 100)),
      number("floor_tolerance_m", &P::floor_tolerance_m, Range::open_closed(0, 2)),
      degrees("max_tilt_deg", &P::max_tilt_rad, Range::open_closed(0, 90)),
      number("min_state_hz", &P::min_state_hz, Range::closed(0, 100)),
      number("max_state_age_s", &P::max_state_age_s, Range::open_closed(0, 60)),
      number("max_body_age_s", &P::max_body_age_s, Range::open_closed(0, 60)),
      number("mocap_min_rate_ratio", &P::mocap_min_rate_ratio, Range::closed(0, 1)),
      number("mocap_max_latency_ms", &P::mocap_max_latency_ms, Range::open_closed(0, 10000)),
      number("settle_s", &P::settle_s, Range::closed(0, 30)),
  };
  return fields;
}

void read_preflight(Reader& r, const YAML::Node& n, PreflightConfig& p) {
  read_fields(r, n, "preflight", preflight_fields(), p);
}

// ---- control socket, flight log -------------------------------------------------------------

const Fields<ControlSocketConfig>& control_socket_fields() {
  using C = ControlSocketConfig;
  static const Fields<C> fields = {
      custom<C>("path",
                [](Reader& r, const YAML::Node& n, const std::string& p, C& s) {
                  std::string path;
                  if (!r.get_string(n, p, "path", path)) return false;
                  const YAML::Node v = Reader::child(n, "path");
                  if (path.front() != '/') {
                    r.error(v, join_path(p, "path"),
                            "must be an absolute path (got '" + path + "')");
                    return false;
                  }
                  if (path.size() > 107) {  // sockaddr_un::sun_path: 108 bytes with the NUL
                    r.error(v, join_path(p, "path"),
                            "is " + std::to_string(path.size()) +
                                " bytes; a Unix socket path holds at most 107");
                    return false;
                  }
                  s.path = path;
                  return true;
                }),
      custom<C>("group",
                [](Reader& r, const YAML::Node& n, const std::string& p, C& s) {
                  std::string group;
                  if (!r.get_string(n, p, "group", group, false, false)) return false;
                  if (!group.empty() && !is_plain_name(group)) {
                    r.error(
                        Reader::child(n, "group"), join_path(p, "group"),
                        "must be a group name (letters, digits, '_', '-'; got '" + group + "')");
                    return false;
                  }
                  s.group = group;
                  return true;
                }),
  };
  return fields;
}

void read_control_socket(Reader& r, const YAML::Node& n, ControlSocketConfig& s) {
  read_fields(r, n, "control_socket", control_socket_fields(), s);
}

const Fields<FlightLogConfig>& flight_log_fields() {
  using F = FlightLogConfig;
  static const Fields<F> fields = {
      flag("enabled", &F::enabled),
      text("directory", &F::directory),
      integer("tick_every", &F::tick_every, Range::closed(1, 1000)),
  };
  return fields;
}

void read_flight_log(Reader& r, const YAML::Node& n, FlightLogConfig& f) {
  read_fields(r, n, "flight_log", flight_log_fields(), f);
}

}  // namespace skein::config::detail
