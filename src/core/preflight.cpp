// The preflight checks (preflight.hpp). Pure; allocates (strings): never in the control loop.
#include "skein/core/preflight.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string_view>

namespace skein::core {

namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

std::string format(const char* fmt, auto... args) {
  char buf[256];
  std::snprintf(buf, sizeof buf, fmt, args...);
  return buf;
}

const char* up_name(UpAxis a) noexcept {
  return a == UpAxis::Z ? "Z" : "Y";
}

/// A pose usable for the placement checks: a tracking-valid latest sample.
bool has_pose(const PreflightDrone& d) noexcept {
  return d.has_sample && d.tracking_valid;
}

bool on_floor(const Vec3& p, const PreflightParams& params, const PreflightLimits& lim) noexcept {
  return std::abs(p.z() - lim.geofence_min.z()) <= params.floor_tolerance_m;
}

bool level(const Quat& q, const PreflightParams& params) noexcept {
  return tilt_of(q.normalized()) <= params.max_tilt_rad;
}

class Builder {
 public:
  explicit Builder(std::vector<PreflightCheck>& out) : out_(out) {}
  void add(std::string_view name, const std::string& drone, bool pass, std::string measured,
           std::string_view advice, bool settling = false) {
    PreflightCheck c;
    c.name = name;
    c.drone = drone;
    c.pass = pass;
    c.measured = std::move(measured);
    if (!pass) c.advice = advice;
    c.settling = !pass && settling;
    out_.push_back(std::move(c));
  }

 private:
  std::vector<PreflightCheck>& out_;
};

void tello_checks(Builder& b, const PreflightDrone& d, const PreflightParams& p,
                  const PreflightLimits& lim) {
  const bool connecting = d.link == LinkState::connecting;
  b.add("link", d.name, d.link == LinkState::ok, to_string(d.link),
        "power the drone on and check it is on the lab network at its configured ip (and that "
        "nothing else holds tello.command_local_port)",
        connecting);
  b.add("sdk_mode", d.name, d.sdk_mode, d.sdk_mode ? "yes" : "no",
        "the drone has not accepted `command`: power-cycle it and check its address", connecting);

  // The rate: LinkQuality counts datagrams over its whole window; a stream younger than the
  // window is rated over the time it has run (else every start right after skeind came up
  // would fail), and one younger than kMinStateSpanS is not rated yet.
  const double span = std::min(d.state_stream_s, lim.state_window_s);
  const double rate = span >= kMinStateSpanS ? d.state_hz * lim.state_window_s / span : 0.0;
  const char* state_advice =
      "state datagrams do not reach this host: let UDP tello.state_port (8890) through the "
      "host's firewall and check the drone sends to this host";
  if (!d.has_state) {
    b.add("state_stream", d.name, false, "no state datagram yet", state_advice, !connecting);
  } else if (d.state_age_s > p.max_state_age_s) {
    b.add("state_stream", d.name, false,
          format("last state %.1f s ago > %.1f s", d.state_age_s, p.max_state_age_s), state_advice);
  } else if (span < kMinStateSpanS) {
    b.add("state_stream", d.name, false, format("stream %.2f s old: rating it", d.state_stream_s),
          state_advice, true);
  } else {
    b.add("state_stream", d.name, rate >= p.min_state_hz,
          format("%.1f Hz %s %.1f Hz", rate, rate >= p.min_state_hz ? ">=" : "<", p.min_state_hz),
          state_advice, span < lim.state_window_s);
  }

  const double need = lim.battery_floor_pct + p.battery_margin_pct;
  if (d.battery_pct < 0)
    b.add("battery", d.name, false, "unknown", "no battery figure yet: check the state stream",
          !d.has_state);
  else
    b.add("battery", d.name, d.battery_pct >= need,
          format("%d %% %s %.0f %%", d.battery_pct, d.battery_pct >= need ? ">=" : "<", need),
          "charge or swap the battery");

  if (!d.has_state) {
    b.add("tello_on_ground", d.name, false, "no state",
          "no height figure yet: check the state stream", !connecting);
  } else {
    const bool down = d.h_cm <= 0 && d.tof_cm <= lim.airborne_tof_cm;
    b.add("tello_on_ground", d.name, down, format("h %d cm, tof %d cm", d.h_cm, d.tof_cm),
          "the drone's own sensors say it is airborne: land it (skeinctl land) and put it on the "
          "floor");
  }

  b.add("identity", d.name, d.identity_problem == nullptr,
        d.identity_problem != nullptr ? d.identity_problem : "ok",
        "the drone at this address is not the one configured: check drones[].serial and ip "
        "(skeinctl lab scan)",
        d.identity_pending);
}

void mocap_checks(Builder& b, const PreflightDrone& d, const PreflightParams& p) {
  b.add("body_bound", d.name, d.bound, d.bound ? "bound" : d.binding_problem,
        "name the rigid body in the mocap software as drones[].body_name (or set body_id)");

  const char* fresh_advice =
      "the cameras do not see the body: check its markers and occlusion, and that the mocap "
      "stream reaches this host";
  if (!d.has_sample)
    b.add("body_fresh", d.name, false, "no sample", fresh_advice);
  else if (!d.tracking_valid)
    b.add("body_fresh", d.name, false, "not tracked (tracking-valid off)", fresh_advice);
  else
    b.add("body_fresh", d.name, d.sample_age_s <= p.max_body_age_s,
          format("age %.0f ms %s %.0f ms", d.sample_age_s * 1e3,
                 d.sample_age_s <= p.max_body_age_s ? "<=" : ">", p.max_body_age_s * 1e3),
          fresh_advice);
}

void mocap_figures(Builder& b, const PreflightDrone& d, const PreflightParams& p,
                   const PreflightLimits& lim) {
  const double need = p.mocap_min_rate_ratio * lim.mocap_rate_hz;
  if (d.mocap_samples < 2)
    b.add("mocap_rate", d.name, false,
          format("%llu samples: not rated yet", static_cast<unsigned long long>(d.mocap_samples)),
          "no samples of this body: see body_bound and body_fresh", d.bound);
  else
    b.add("mocap_rate", d.name, d.mocap_rate_hz >= need,
          format("%.0f Hz %s %.0f Hz", d.mocap_rate_hz, d.mocap_rate_hz >= need ? ">=" : "<", need),
          "the stream is slower than mocap.rate_hz: check the mocap software's frame rate and "
          "the network");
  const bool lat_ok = d.mocap_samples >= 1 && d.mocap_latency_ms <= p.mocap_max_latency_ms;
  b.add("mocap_latency", d.name, lat_ok,
        d.mocap_samples == 0 ? std::string("no samples")
                             : format("%.1f ms %s %.0f ms", d.mocap_latency_ms, lat_ok ? "<=" : ">",
                                      p.mocap_max_latency_ms),
        "the samples arrive late: check the network path and the mocap host's load");
}

void placement_checks(Builder& b, std::span<const PreflightDrone> drones, std::size_t i,
                      const PreflightParams& p, const PreflightLimits& lim) {
  const PreflightDrone& d = drones[i];
  if (!has_pose(d)) {
    for (const char* name : {"on_floor", "level", "in_geofence", "separation"})
      b.add(name, d.name, false, "no tracking-valid pose", "see body_fresh");
    return;
  }
  const Vec3& pos = d.position;
  const double floor = lim.geofence_min.z();
  b.add("on_floor", d.name, on_floor(pos, p, lim),
        format("z %.2f m, floor %.2f m +- %.2f m", pos.z(), floor, p.floor_tolerance_m),
        "put the drone on the floor (or check the mocap ground plane and safety.geofence_min.z)");
  const double tilt = tilt_of(d.orientation.normalized());
  b.add("level", d.name, tilt <= p.max_tilt_rad,
        format("tilt %.0f deg %s %.0f deg", tilt * kRadToDeg, tilt <= p.max_tilt_rad ? "<=" : ">",
               p.max_tilt_rad * kRadToDeg),
        "set the drone level on flat floor (or re-create its rigid body with the drone level)");
  const bool inside = pos.x() >= lim.geofence_min.x() && pos.x() <= lim.geofence_max.x() &&
                      pos.y() >= lim.geofence_min.y() && pos.y() <= lim.geofence_max.y() &&
                      pos.z() <= lim.geofence_max.z();
  b.add("in_geofence", d.name, inside,
        format("(%.2f, %.2f, %.2f) in [%.1f, %.1f] x [%.1f, %.1f], z <= %.1f", pos.x(), pos.y(),
               pos.z(), lim.geofence_min.x(), lim.geofence_max.x(), lim.geofence_min.y(),
               lim.geofence_max.y(), lim.geofence_max.z()),
        "move the drone inside safety.geofence_min/max");

  double nearest = std::numeric_limits<double>::infinity();
  const PreflightDrone* other = nullptr;
  for (std::size_t k = 0; k < drones.size(); ++k) {
    if (k == i || !has_pose(drones[k])) continue;
    const double dist = (drones[k].position - pos).norm();
    if (dist < nearest) nearest = dist, other = &drones[k];
  }
  if (other == nullptr)
    b.add("separation", d.name, true, "no other body", "");
  else
    b.add("separation", d.name, nearest >= lim.min_separation_m,
          format("%.2f m from %s %s %.2f m", nearest, other->name.c_str(),
                 nearest >= lim.min_separation_m ? ">=" : "<", lim.min_separation_m),
          "move the drones apart (at least safety.min_separation_m, centre to centre)");
}

/// up_axis: how many bodies are on the floor and level as read, and as read under the other
/// up axis (the raw values converted back with the configured axis, then with the other).
void up_axis_check(Builder& b, std::span<const PreflightDrone> drones, const PreflightParams& p,
                   const PreflightLimits& lim) {
  const UpAxis other = lim.up_axis == UpAxis::Z ? UpAxis::Y : UpAxis::Z;
  int posed = 0, fit = 0, fit_other = 0;
  for (const PreflightDrone& d : drones) {
    if (!has_pose(d)) continue;
    ++posed;
    if (on_floor(d.position, p, lim) && level(d.orientation, p)) ++fit;
    Pose as_read;
    as_read.position = d.position;
    as_read.orientation = d.orientation.normalized();
    Vec3 raw_p;
    Quat raw_q;
    pose_to_mocap(as_read, lim.up_axis, raw_p, raw_q);
    const Pose alt = pose_from_mocap(raw_p, raw_q, other);
    if (on_floor(alt.position, p, lim) && level(alt.orientation, p)) ++fit_other;
  }
  const bool wrong = posed > 0 && fit < posed && fit_other == posed;
  std::string advice = std::string("set mocap.up_axis: ") + up_name(other) +
                       " (the mocap software streams " + up_name(other) + "-up)";
  b.add("up_axis", "", !wrong,
        format("%d of %d bodies on the floor and level as %s-up, %d as %s-up", fit, posed,
               up_name(lim.up_axis), fit_other, up_name(other)),
        advice);
}

}  // namespace

std::vector<PreflightCheck> run_preflight(std::span<const PreflightDrone> drones,
                                          const PreflightParams& params,
                                          const PreflightLimits& limits) {
  std::vector<PreflightCheck> out;
  Builder b(out);
  for (std::size_t i = 0; i < drones.size(); ++i) {
    tello_checks(b, drones[i], params, limits);
    mocap_checks(b, drones[i], params);
    mocap_figures(b, drones[i], params, limits);
    placement_checks(b, drones, i, params, limits);
  }
  up_axis_check(b, drones, params, limits);
  return out;
}

bool preflight_pass(std::span<const PreflightCheck> checks) noexcept {
  return std::all_of(checks.begin(), checks.end(), [](const PreflightCheck& c) { return c.pass; });
}

bool preflight_settling(std::span<const PreflightCheck> checks) noexcept {
  bool any = false;
  for (const PreflightCheck& c : checks) {
    if (c.pass) continue;
    if (!c.settling) return false;
    any = true;
  }
  return any;
}

std::string preflight_failures(std::span<const PreflightCheck> checks) {
  std::string out;
  for (const PreflightCheck& c : checks) {
    if (c.pass) continue;
    if (!out.empty()) out += "; ";
    out += c.name;
    if (!c.drone.empty()) out += " " + c.drone;
    out += ": " + c.measured;
    if (!c.advice.empty()) out += " (" + c.advice + ")";
  }
  return out;
}

}  // namespace skein::core
