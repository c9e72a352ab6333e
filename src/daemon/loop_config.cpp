// Config -> core params for the control loop (see loop_config.hpp).
#include "skein/daemon/loop_config.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <vector>

#include "skein/config/loader.hpp"
#include "skein/core/formation.hpp"

namespace skein::daemon {

void resolve_generated_formations(config::Config& cfg) {
  std::vector<std::string> followers;
  for (const auto& d : cfg.drones)
    if (d.name != cfg.leader) followers.push_back(d.name);
  const int n = static_cast<int>(followers.size());
  for (auto& f : cfg.formations) {
    if (f.shape == config::FormationShape::listed) {
      if (f.drones.size() != f.slots.size())
        throw std::invalid_argument("formation '" + f.name + "': drones and slots differ in count");
      continue;
    }
    const core::Formation g = config::generate_formation(f, n);
    if (g.slots.size() != followers.size())
      throw std::invalid_argument("formation '" + f.name + "': generator made " +
                                  std::to_string(g.slots.size()) + " slots for " +
                                  std::to_string(n) + " followers");
    f.drones = followers;
    f.slots = g.slots;
    f.shape = config::FormationShape::listed;
  }
}

core::SupervisorParams supervisor_params(const config::Config& cfg) {
  const auto& s = cfg.safety;
  core::SupervisorParams p;
  p.mocap_hover_timeout_s = s.mocap_hover_timeout_s;
  p.mocap_land_timeout_s = s.mocap_land_timeout_s;
  p.leader_hold_timeout_s = s.leader_hold_timeout_s;
  p.leader_land_timeout_s = s.leader_land_timeout_s;
  p.geofence_min = s.geofence_min;
  p.geofence_max = s.geofence_max;
  p.geofence_lookahead_s = s.geofence_lookahead_s;
  p.min_separation_m = s.min_separation_m;
  p.battery_floor_pct = s.battery_floor_pct;
  p.max_speed_mps = s.max_speed_mps;
  p.max_tilt_rad = s.max_tilt_rad;
  p.form_up_s = cfg.control.form_up_s;
  p.takeoff_timeout_s = std::max(25.0, 1.25 * cfg.tello.takeoff_timeout_s);
  p.checks = cfg.flight_checks;
  p.reference_timeout_s = cfg.dds.reference_timeout_s;
  return p;
}

core::DroneModel xy_tuning_model(const core::DroneModel& m) noexcept {
  core::DroneModel t = m;
  t.x.k = 0.5 * (core::mean_gain(m.x) + core::mean_gain(m.y));
  t.x.k_neg = 0.0;
  t.x.tau_s = std::max(m.x.tau_s, m.y.tau_s);
  t.x.delay_s = std::max(m.x.delay_s, m.y.delay_s);
  return t;
}

core::LawGains law_gains(const config::ControlConfig& c, const core::DroneModel& m) {
  core::LawGains g;
  g.xy = c.xy;
  g.z = c.z;
  g.yaw = c.yaw;
  g.leader_feedforward = c.leader_feedforward;
  g.model = m;
  if (c.tuning == config::TuningMode::auto_) {
    core::TuningRule rule = c.auto_tuning;
    rule.predictor = c.predictor;
    g.xy = core::simc_gains(xy_tuning_model(m).x, rule, c.xy);
    g.z = core::simc_gains(m.z, rule, c.z);
    g.yaw = core::simc_gains(m.yaw, rule, c.yaw);
  }
  return g;
}
}  // namespace skein::daemon
