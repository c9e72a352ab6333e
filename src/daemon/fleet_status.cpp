#include "skein/daemon/fleet_status.hpp"

#include "skein/core/supervisor.hpp"
#include "skein/daemon/status.hpp"

namespace skein::daemon {

nlohmann::json status_json(const FleetStatus& status, const std::vector<std::string>& names,
                           const std::vector<std::pair<std::string, std::uint64_t>>& counters) {
  const FleetView f = status.fleet();
  Status s;
  s.state = core::to_string(static_cast<core::FleetState>(f.state));
  s.formation = f.formation;
  s.trajectory = f.trajectory;
  s.loop.rate_hz = f.rate_hz;
  s.loop.lateness_p99_us = f.lateness_p99_us;
  s.loop.overruns = f.overruns;
  for (const auto& [k, v] : counters) s.counters[k] = v;
  s.counters["log_records_dropped"] = f.dropped_logs;
  s.counters["replies_dropped"] = f.dropped_replies;
  s.counters["poses_rejected"] = f.rejected_poses;
  std::vector<DroneView> views;
  for (std::size_t i = 0; i < status.size(); ++i) {
    const DroneView v = status.drone(i);
    views.push_back(v);
    DroneStatus d;
    d.name = i < names.size() ? names[i] : std::to_string(i);
    d.role = v.leader ? "leader" : "follower";
    d.link = core::to_string(static_cast<core::LinkState>(v.link));
    d.flight = core::to_string(static_cast<core::FlightStatus>(v.flight));
    d.battery = v.battery;
    d.mocap_age_ms = v.mocap_age_s < 0 ? -1.0 : v.mocap_age_s * 1000.0;
    d.position = {v.position[0], v.position[1], v.position[2]};
    d.yaw = v.yaw;
    d.formation_error_m = v.formation_error;
    s.drones.push_back(d);
  }
  nlohmann::json j = to_json(s);
  // Extensions beyond the documented schema (readers tolerate extra fields).
  j["tick"] = f.tick;
  j["trajectory_time_s"] = f.trajectory_time;
  j["loop"]["compute_p99_us"] = f.compute_p99_us;
  j["loop"]["lateness_max_us"] = f.lateness_max_us;
  j["loop"]["late_wakeups"] = f.late_wakeups;
  for (std::size_t i = 0; i < views.size() && i < j["drones"].size(); ++i) {
    const DroneView& v = views[i];
    auto& d = j["drones"][i];
    d["mode"] = core::to_string(static_cast<core::DroneMode>(v.mode));
    d["reason"] = core::to_string(static_cast<core::Reason>(v.reason));
    d["retired"] = v.retired;
    d["setpoint"] = {v.setpoint[0], v.setpoint[1], v.setpoint[2]};
    d["rc"] = {v.rc[0], v.rc[1], v.rc[2], v.rc[3]};
    const tello::LinkQuality& q = v.quality;
    // lost_pct: of the last lost_window commands that expect a reply; lost/answered since start.
    d["link_quality"] = {{"state_hz", q.state_hz},     {"lost_pct", q.lost_pct},
                         {"lost_window", q.window},    {"lost", q.lost},
                         {"answered", q.answered},     {"rtt_p50_ms", q.rtt_p50_ms},
                         {"rtt_p99_ms", q.rtt_p99_ms}, {"garbage", q.garbage}};
    d["action"] = {{"action", std::string(tello::action_name(v.action.action))},
                   {"result", std::string(tello::action_result_name(v.action.result))},
                   {"error_kind", std::string(tello::error_kind_name(v.action.error_kind))},
                   {"error", std::string(v.action.error)},
                   {"attempts", v.action.attempts}};
  }
  return j;
}

}  // namespace skein::daemon
