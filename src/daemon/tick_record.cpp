// A tick's records and event texts (see tick_record.hpp).
#include "skein/daemon/tick_record.hpp"

#include <cstring>

#include <cstdio>

#include "skein/daemon/flight_log.hpp"

namespace skein::daemon {

LogRecord* next_log(Outputs& out, std::int64_t now_ns, std::uint32_t tick) noexcept {
  if (out.n_logs >= out.logs.size()) {
    ++out.dropped_logs;
    return nullptr;
  }
  LogRecord* r = &out.logs[out.n_logs++];
  *r = LogRecord{};
  r->t_ns = now_ns;
  r->tick = tick;
  return r;
}

void push_event(Outputs& out, std::int64_t now_ns, std::uint32_t tick, core::FleetState st,
                int drone, const char* kind, const char* text) noexcept {
  LogRecord* r = next_log(out, now_ns, tick);
  if (!r) return;
  r->type = LogRecord::Type::event;
  r->drone = drone < 0 ? kFleetEvent : static_cast<std::uint16_t>(drone);
  r->fleet_state = st;
  r->event = LogRecord::Event{};
  set_field(r->event.kind, kind);
  set_field(r->event.text, text);
}

void binding_text(char* out, std::size_t n, const char* name,
                  const core::BindingState& b) noexcept {
  char why[200];
  core::describe(b, why, sizeof why);
  if (b.bound() && b.id >= 0)
    std::snprintf(out, n, "%s %s (streaming id %d)", name, core::to_string(b.state),
                  static_cast<int>(b.id));
  else if (b.bound())
    std::snprintf(out, n, "%s %s", name, core::to_string(b.state));
  else
    std::snprintf(out, n, "%s %s", name, why);
}

void link_text(char* out, std::size_t n, const tello::LinkQuality& q) noexcept {
  std::snprintf(out, n,
                "state %.1f/s lost %.1f%% of %u (%llu total) rtt p50 %.1f p99 %.1f ms "
                "garbage %llu",
                q.state_hz, q.lost_pct, q.window, static_cast<unsigned long long>(q.lost),
                q.rtt_p50_ms, q.rtt_p99_ms, static_cast<unsigned long long>(q.garbage));
}

const char* supervisor_event_kind(const core::SupervisorEvent& e) noexcept {
  switch (e.kind) {
    case core::SupervisorEvent::Kind::fleet_state:
      return "state";
    case core::SupervisorEvent::Kind::drone_mode:
      return "mode";
    case core::SupervisorEvent::Kind::pose_rejected:
      return "pose_rejected";
    case core::SupervisorEvent::Kind::reseeded:
      return "reseeded";
    case core::SupervisorEvent::Kind::alert:
      return e.reason == core::Reason::identity ? "identity" : "telemetry";
  }
  return "";
}

void supervisor_event_text(char* out, std::size_t n, const core::SupervisorEvent& e,
                           const char* name, const char* note) noexcept {
  switch (e.kind) {
    case core::SupervisorEvent::Kind::fleet_state:
      std::snprintf(out, n, "%s -> %s%s%s", core::to_string(e.from_state),
                    core::to_string(e.to_state), e.reason != core::Reason::none ? " " : "",
                    e.reason != core::Reason::none ? core::to_string(e.reason) : "");
      return;
    case core::SupervisorEvent::Kind::drone_mode:
      std::snprintf(out, n, "%s %s (%s)", name, core::to_string(e.mode), core::to_string(e.reason));
      return;
    case core::SupervisorEvent::Kind::pose_rejected:
      std::snprintf(out, n, "%s implausible pose rejected", name);
      return;
    case core::SupervisorEvent::Kind::reseeded:
      std::snprintf(out, n, "%s track re-seeded", name);
      return;
    case core::SupervisorEvent::Kind::alert:
      std::snprintf(out, n, "%s", note);
      return;
  }
  if (n > 0) out[0] = '\0';
}

DroneRecord drone_record(const core::DroneStatus& st, const core::DroneInput& in, bool leader,
                         const LawTick& law, const tello::RcCommand& rc) noexcept {
  DroneRecord v;
  v.mode = st.mode;
  v.reason = st.reason;
  v.link = in.link;
  v.flight = in.flight;
  v.leader = leader;
  v.retired = st.retired;
  v.pose_ok = st.pose_ok;
  v.mocap_age_s = st.tracked ? st.mocap_age_s : -1.0;
  for (int k = 0; k < 3; ++k) {
    v.position[k] = st.position[k];
    v.velocity[k] = st.velocity[k];
    v.setpoint[k] = law.law ? law.out.desired_position[k] : st.position[k];
  }
  v.yaw = st.yaw;
  v.setpoint_yaw = law.law ? law.out.desired_yaw : st.yaw;
  v.setpoint_ahead_s = law.law ? law.ahead_s : 0.0;
  // |e| of eq. 5 (leader frame) for a follower in formation, else 0.
  v.formation_error =
      law.law && st.mode == core::DroneMode::form ? law.out.formation_error.norm() : 0.0;
  v.rc[0] = rc.a;
  v.rc[1] = rc.b;
  v.rc[2] = rc.c;
  v.rc[3] = rc.d;
  v.rejected_poses = st.rejected_poses;
  return v;
}

void record_drone(Outputs& out, std::size_t i, const DroneRecord& r, std::int64_t now_ns,
                  std::uint32_t tick, core::FleetState st) noexcept {
  DroneRecord& v = out.views[i];
  const int battery = v.battery;  // from the snapshot (step() sets them before the laws run)
  const tello::LinkQuality quality = v.quality;
  const tello::ActionStatus action = v.action;
  DroneRecord identity;  // address, serial, verdict: also from the snapshot
  std::memcpy(identity.address, v.address, sizeof v.address);
  std::memcpy(identity.serial, v.serial, sizeof v.serial);
  identity.identity = v.identity;
  v = r;
  v.battery = battery;
  v.quality = quality;
  v.action = action;
  std::memcpy(v.address, identity.address, sizeof v.address);
  std::memcpy(v.serial, identity.serial, sizeof v.serial);
  v.identity = identity.identity;
  if (LogRecord* l = next_log(out, now_ns, tick)) {
    l->type = LogRecord::Type::tick;
    l->drone = static_cast<std::uint16_t>(i);
    l->fleet_state = st;
    l->record = v;
  }
}

}  // namespace skein::daemon
