// The status JSON from the published views (see fleet_status.hpp; schema in status.hpp).
#include "skein/daemon/fleet_status.hpp"

#include "skein/core/supervisor.hpp"

namespace skein::daemon {

using nlohmann::json;

void to_json(json& j, const DroneRecord& v) {
  const tello::LinkQuality& q = v.quality;
  j = {{"role", v.leader ? "leader" : "follower"},
       {"link", core::to_string(v.link)},
       {"flight", core::to_string(v.flight)},
       {"battery", v.battery},
       {"mocap_age_ms", v.mocap_age_s < 0 ? -1.0 : v.mocap_age_s * 1000.0},
       {"position", {v.position[0], v.position[1], v.position[2]}},
       {"yaw", v.yaw},
       {"formation_error_m", v.formation_error},
       // Beyond the documented schema (readers tolerate extra fields).
       {"mode", core::to_string(v.mode)},
       {"reason", core::to_string(v.reason)},
       {"retired", v.retired},
       {"ip", std::string(v.address)},
       {"serial", std::string(v.serial)},
       {"identity", std::string(tello::identity_name(v.identity))},
       {"setpoint", {v.setpoint[0], v.setpoint[1], v.setpoint[2]}},
       {"rc", {v.rc[0], v.rc[1], v.rc[2], v.rc[3]}},
       // lost_pct: of the last lost_window commands that expect a reply; lost/answered since
       // start.
       {"link_quality",
        {{"state_hz", q.state_hz},
         {"lost_pct", q.lost_pct},
         {"lost_window", q.window},
         {"lost", q.lost},
         {"answered", q.answered},
         {"rtt_p50_ms", q.rtt_p50_ms},
         {"rtt_p99_ms", q.rtt_p99_ms},
         {"garbage", q.garbage}}},
       {"action",
        {{"action", std::string(tello::action_name(v.action.action))},
         {"result", std::string(tello::action_result_name(v.action.result))},
         {"error_kind", std::string(tello::error_kind_name(v.action.error_kind))},
         {"error", std::string(v.action.error)},
         {"attempts", v.action.attempts}}}};
}

namespace {

json loop_json(const FleetView& f, const LoopTicks* ticks) {
  json l = {{"rate_hz", f.rate_hz},
            {"lateness_p99_us", f.lateness_p99_us},
            {"overruns", f.overruns},
            {"compute_p99_us", f.compute_p99_us},
            {"lateness_max_us", f.lateness_max_us},
            {"late_wakeups", f.late_wakeups}};
  // Figures, not drops: beside the loop's own, never on the counters' "drops:" line.
  if (ticks) {
    l["aligned_ticks"] = ticks->aligned;
    l["unaligned_ticks"] = ticks->unaligned;
  }
  return l;
}

json mocap_json(const mocap::SourceStats& ms) {
  json m = {{"protocol", ms.protocol}, {"connected", ms.connected}, {"frames", ms.frames}};
  if (ms.pings > 0)  // VRPN: the server's liveness, from the client's pings and its pongs
    m["ping"] = {{"pings", ms.pings},
                 {"pongs", ms.pongs},
                 {"rtt_ms", ms.ping_rtt_ms},
                 {"rtt_max_ms", ms.ping_rtt_max_ms},
                 {"pong_overdue", ms.pong_overdue}};
  return m;
}

}  // namespace

json status_json(const FleetStatus& status, const std::vector<std::string>& names,
                 const std::vector<std::pair<std::string, std::uint64_t>>& counters,
                 const mocap::SourceStats* mocap, const LoopTicks* ticks) {
  const FleetView f = status.fleet();
  json c = json::object();
  for (const auto& [k, v] : counters) c[k] = v;
  c["log_records_dropped"] = f.dropped_logs;
  c["replies_dropped"] = f.dropped_replies;
  c["poses_rejected"] = f.rejected_poses;
  json drones = json::array();
  for (std::size_t i = 0; i < status.size(); ++i) {
    json d = status.drone(i);
    d["name"] = i < names.size() ? names[i] : std::to_string(i);
    // Each drone's body binding (bodies are in binding order = drone order).
    if (mocap && i < mocap->bodies.size()) {
      d["mocap_body"] = mocap->bodies[i].binding;
      if (!mocap->bodies[i].binding_detail.empty())
        d["mocap_body_problem"] = mocap->bodies[i].binding_detail;
    }
    drones.push_back(std::move(d));
  }
  json j = {
      {"state", core::to_string(static_cast<core::FleetState>(f.state))},
      {"formation", std::string(f.formation)},
      {"trajectory", std::string(f.trajectory)},
      {"loop", loop_json(f, ticks)},
      {"counters", c},
      {"drones", drones},
      {"tick", f.tick},
      {"trajectory_time_s", f.trajectory_time},
      {"formup_left_s", f.formup_left_s},
      {"identify_flight",
       {{"flying", f.identifying}, {"segment", f.ident_segment}, {"segments", f.ident_segments}}}};
  if (f.alert[0] != '\0') j["alert"] = std::string(f.alert);
  if (mocap) j["mocap"] = mocap_json(*mocap);
  return j;
}

}  // namespace skein::daemon
