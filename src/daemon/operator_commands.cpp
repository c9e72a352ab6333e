// Operator requests -> core commands, refusals and reload checks (see operator_commands.hpp).
#include "skein/daemon/operator_commands.hpp"

#include <cstdio>
#include <string_view>

#include "skein/core/limits.hpp"

namespace skein::daemon {

int find_formation(const config::Config& c, const char* name) noexcept {
  const char* want = (name && *name) ? name : c.default_formation.c_str();
  for (std::size_t f = 0; f < c.formations.size(); ++f)
    if (c.formations[f].name == want) return static_cast<int>(f);
  return -1;
}

int find_trajectory(const config::Config& c, const char* name) noexcept {
  const char* want = (name && *name) ? name : c.default_trajectory.c_str();
  for (std::size_t f = 0; f < c.trajectories.size(); ++f)
    if (c.trajectories[f].name == want) return static_cast<int>(f);
  if (c.dds.enabled && std::string_view(want) == kExternalTrajectoryName)
    return kExternalTrajectory;
  return -1;
}

const char* trajectory_name(const config::Config& c, int trajectory) noexcept {
  if (trajectory == kExternalTrajectory) return kExternalTrajectoryName;
  if (trajectory < 0 || static_cast<std::size_t>(trajectory) >= c.trajectories.size()) return "";
  return c.trajectories[static_cast<std::size_t>(trajectory)].name.c_str();
}

int find_drone(const config::Config& c, const char* name) noexcept {
  for (std::size_t i = 0; i < c.drones.size(); ++i)
    if (c.drones[i].name == name) return static_cast<int>(i);
  return -1;
}

bool same_drones(const config::Config& a, const config::Config& b) noexcept {
  if (a.drones.size() != b.drones.size() || a.leader != b.leader) return false;
  for (std::size_t i = 0; i < a.drones.size(); ++i) {
    const auto &x = a.drones[i], &y = b.drones[i];
    if (x.name != y.name || x.ip != y.ip || x.serial != y.serial || x.body_id != y.body_id ||
        x.body_name != y.body_name)
      return false;
  }
  return true;
}

const char* dds_difference(const dds::DdsOptions& a, const dds::DdsOptions& b) noexcept {
  if (a.enabled != b.enabled) return "enabled";
  if (a.domain != b.domain) return "domain";
  if (a.ns != b.ns) return "namespace";
  if (a.daemon_id != b.daemon_id) return "daemon_id";
  if (a.remote_leader != b.remote_leader) return "remote_leader";
  if (a.follower_daemons != b.follower_daemons) return "follower_daemons";
  if (a.peers != b.peers) return "peers";
  if (a.interface != b.interface) return "interface";
  if (a.publish_divisor != b.publish_divisor) return "publish_divisor";
  return nullptr;
}

bool check_formations(const config::Config& c, char* why, std::size_t n) noexcept {
  if (c.formations.size() > core::kMaxFormations) {
    std::snprintf(why, n, "more than %zu formations", core::kMaxFormations);
    return false;
  }
  for (const auto& spec : c.formations) {
    if (spec.shape != config::FormationShape::listed || spec.drones.size() != spec.slots.size()) {
      std::snprintf(why, n, "formation '%s' is not resolved to listed slots", spec.name.c_str());
      return false;
    }
    for (const auto& d : spec.drones)  // another daemon's drones: with follower daemons only
      if (c.drone_index(d) < 0 && c.dds.follower_daemons.empty()) {
        std::snprintf(why, n, "formation '%s' names unknown drone '%s'", spec.name.c_str(),
                      d.c_str());
        return false;
      }
  }
  return true;
}

namespace {

Resolved refused(const char* format, const char* arg) noexcept {
  Resolved q;
  std::snprintf(q.text, sizeof q.text, format, arg);
  return q;
}

Resolved accepted(core::CommandKind kind, const char* text) noexcept {
  Resolved q;
  q.ok = true;
  q.cmd.kind = kind;
  std::snprintf(q.text, sizeof q.text, "%s", text);
  return q;
}

Resolved resolve_start(const OpRequest& r, const config::Config& cfg) noexcept {
  const int f = find_formation(cfg, r.arg);
  const int tr = find_trajectory(cfg, r.arg2);
  if (f < 0) return refused("unknown formation '%s'", r.arg);
  if (tr == -1) return refused("unknown trajectory '%s'", r.arg2);
  Resolved q = accepted(core::CommandKind::start, "");
  q.formation = f;
  q.trajectory = tr;
  std::snprintf(q.text, sizeof q.text, "starting: formation %s, trajectory %s",
                cfg.formations[static_cast<std::size_t>(f)].name.c_str(), trajectory_name(cfg, tr));
  return q;
}

Resolved resolve_land(const OpRequest& r, const config::Config& cfg) noexcept {
  if (r.arg[0] == '\0') return accepted(core::CommandKind::land, "landing all");
  const int d = find_drone(cfg, r.arg);
  if (d < 0) return refused("unknown drone '%s'", r.arg);
  Resolved q = accepted(core::CommandKind::land, "");
  q.cmd.drone = d;
  std::snprintf(q.text, sizeof q.text, "landing %s", r.arg);
  return q;
}

}  // namespace

Resolved resolve(const OpRequest& r, const config::Config& cfg) noexcept {
  switch (r.kind) {
    case OpKind::start:
      return resolve_start(r, cfg);
    case OpKind::stop:
      return accepted(core::CommandKind::stop, "landing all, then idle");
    case OpKind::hold:
      return accepted(core::CommandKind::hold, "holding");
    case OpKind::emergency:
      return accepted(core::CommandKind::emergency, "EMERGENCY: motors off");
    case OpKind::land:
      return resolve_land(r, cfg);
    case OpKind::trajectory: {
      const int tr = r.arg[0] ? find_trajectory(cfg, r.arg) : -1;
      if (tr == -1) return refused("unknown trajectory '%s'", r.arg);
      Resolved q = accepted(core::CommandKind::trajectory, "");
      q.trajectory = tr;
      std::snprintf(q.text, sizeof q.text, "trajectory %s (forming up at its start first)", r.arg);
      return q;
    }
    case OpKind::formation: {
      const int f = r.arg[0] ? find_formation(cfg, r.arg) : -1;
      if (f < 0) return refused("unknown formation '%s'", r.arg);
      Resolved q = accepted(core::CommandKind::formation, "");
      q.formation = f;
      return q;
    }
    case OpKind::reload:    // ControlStep::handle_reload
    case OpKind::identify:  // ControlStep::handle_identify
      break;
  }
  return refused("%s", "unknown request");
}

IdentRequest resolve_identify(const OpRequest& r, const config::Config& cfg) noexcept {
  IdentRequest q;
  const std::size_t n = cfg.drones.size();
  auto each = [](const char* list, auto&& fn) {  // comma-separated items, no allocation
    const char* p = list;
    while (*p != '\0') {
      const char* e = p;
      while (*e != '\0' && *e != ',') ++e;
      if (e > p) fn(p, static_cast<std::size_t>(e - p));
      p = *e == ',' ? e + 1 : e;
    }
  };
  each(r.arg, [&](const char* p, std::size_t len) {
    for (std::size_t i = 0; i < n; ++i) {
      const std::string& name = cfg.drones[i].name;
      if (name.size() == len && name.compare(0, len, p, len) == 0) {
        if (i >= core::kMaxIdentDrones)
          std::snprintf(q.text, sizeof q.text, "identify: %.*s is beyond the first %zu drones",
                        static_cast<int>(len), p, core::kMaxIdentDrones);
        else
          q.drones |= 1u << i;
        return;
      }
    }
    std::snprintf(q.text, sizeof q.text, "identify: no drone '%.*s'", static_cast<int>(len), p);
  });
  each(r.arg2, [&](const char* p, std::size_t len) {
    for (std::size_t k = 0; k < 4; ++k) {
      if (core::name_of(core::kAxisNames, core::kAllAxes[k]) == std::string_view(p, len)) {
        q.axes |= static_cast<std::uint8_t>(1u << k);
        return;
      }
    }
    std::snprintf(q.text, sizeof q.text, "identify: no axis '%.*s' (x, y, z, yaw)",
                  static_cast<int>(len), p);
  });
  if (q.text[0] != '\0') return q;
  if (r.arg[0] == '\0')
    for (std::size_t i = 0; i < n && i < core::kMaxIdentDrones; ++i) q.drones |= 1u << i;
  if (r.arg2[0] == '\0') q.axes = 0x0f;
  q.ok = true;
  return q;
}

ReloadCheck check_reload(const config::Config& cur, const config::Config& next, bool switch_busy,
                         core::FleetState st, int formation, int trajectory, char* why,
                         std::size_t n) noexcept {
  ReloadCheck c;
  if (!same_drones(cur, next)) {
    c.refusal = "reload cannot change the drones or the leader";
    return c;
  }
  if (const char* f = dds_difference(cur.dds, next.dds)) {
    std::snprintf(why, n, "reload: dds.%s differs: restart skeind to change it", f);
    c.refusal = why;
    return c;
  }
  if (switch_busy) {
    c.refusal = "reload refused during a formation switch or form-up";
    return c;
  }
  if (!check_formations(next, why, n)) {
    c.refusal = why;
    return c;
  }
  c.running = st != core::FleetState::idle && st != core::FleetState::landed;
  if (!cur.formations.empty())
    c.formation =
        find_formation(next, cur.formations[static_cast<std::size_t>(formation)].name.c_str());
  if (trajectory == kExternalTrajectory || !cur.trajectories.empty())
    c.trajectory = find_trajectory(next, trajectory_name(cur, trajectory));
  if (c.running && (c.formation < 0 || c.trajectory == -1))
    c.refusal = "reload would remove the formation or trajectory in use";
  return c;
}

}  // namespace skein::daemon
