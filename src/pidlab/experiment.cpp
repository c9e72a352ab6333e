#include "skein/pidlab/experiment.hpp"

#include <cmath>
#include <cstdio>
#include <span>

#include "skein/pidlab/metrics.hpp"

namespace skein::pidlab {

std::string check_scenario(const Scenario& s) {
  char buf[160];
  auto bad = [&](const char* what, double v) {
    std::snprintf(buf, sizeof buf, "scenario: %s, got %g", what, v);
    return std::string(buf);
  };
  if (!std::isfinite(s.setpoint) || s.setpoint == 0.0)
    return bad("setpoint must be finite and non-zero (the plant starts at 0)", s.setpoint);
  if (!std::isfinite(s.disturbance)) return bad("disturbance must be finite", s.disturbance);
  if (!std::isfinite(s.dt_s) || s.dt_s <= 0.0) return bad("dt must be > 0", s.dt_s);
  if (!std::isfinite(s.horizon_s) || s.horizon_s < 10.0 * s.dt_s || s.horizon_s / s.dt_s > 2e5)
    return bad("horizon must be between 10 and 200000 steps of dt (seconds)", s.horizon_s);
  if (!std::isfinite(s.t_dist_s) || s.t_dist_s <= s.dt_s || s.t_dist_s >= s.horizon_s)
    return bad("disturbance time must lie strictly inside the horizon (seconds)", s.t_dist_s);
  if (!(s.settle_band > 0.0 && s.settle_band < 1.0))
    return bad("settle band must be in (0, 1)", s.settle_band);
  return {};
}

core::PidGains default_gains() noexcept {
  core::PidGains g;
  g.kp = 0.8;
  g.ki = 3.0;
  g.kd = 0.02;
  g.u_max = 100.0;
  g.nu = 0.7;
  g.e_max = 20.0;
  g.i_max = 0.0;
  g.kb = 0.0;
  g.d_cutoff_hz = 0.0;
  return g;
}

Trace simulate(const Plant& plant, core::PidGains gains, core::AntiWindup strategy,
               const Scenario& sc) {
  Trace tr;
  tr.strategy = strategy;
  if (!check_scenario(sc).empty()) return tr;
  gains.anti_windup = strategy;
  const auto n = static_cast<std::size_t>(std::llround(sc.horizon_s / sc.dt_s)) + 1;
  for (auto* v : {&tr.t_s, &tr.setpoint, &tr.output, &tr.error, &tr.command}) v->reserve(n);
  tr.regime.reserve(n);
  core::PidState pid;
  PlantState ps;
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * sc.dt_s;
    const double r = (t < sc.t_dist_s - 0.5 * sc.dt_s) ? sc.setpoint : sc.disturbance;
    const double e = r - ps.y;
    const double u = core::pid_update(gains, pid, e, sc.dt_s);
    tr.t_s.push_back(t);
    tr.setpoint.push_back(r);
    tr.output.push_back(ps.y);
    tr.error.push_back(e);
    tr.command.push_back(u);
    tr.regime.push_back(pid.regime);
    plant_step(plant, ps, u, sc.dt_s);
  }
  return tr;
}

Metrics evaluate(const Trace& tr, const Scenario& sc) {
  Metrics m;
  const std::size_t n = tr.t_s.size();
  if (n == 0 || tr.output.size() != n || tr.error.size() != n) return m;
  std::size_t split = 0;  // first sample of the disturbance segment
  while (split < n && tr.t_s[split] < sc.t_dist_s - 0.5 * sc.dt_s) ++split;
  const std::span<const double> t(tr.t_s), y(tr.output);
  const auto t1 = t.first(split), y1 = y.first(split);
  const auto t2 = t.subspan(split), y2 = y.subspan(split);
  const double y0 = tr.output[0];
  m.overshoot_pct = overshoot_pct(y1, y0, sc.setpoint);
  m.rise_time_s = rise_time(t1, y1, y0, sc.setpoint);
  m.settling_time_s =
      settling_time(t1, y1, t[0], sc.setpoint, sc.settle_band * std::abs(sc.setpoint - y0));
  m.iae = iae(t, tr.error);
  if (!t2.empty())
    m.recovery_time_s = settling_time(t2, y2, sc.t_dist_s, sc.disturbance,
                                      sc.settle_band * std::abs(sc.disturbance));
  m.max_abs_command = max_abs(tr.command);
  for (core::PidRegime r : tr.regime) ++m.regime_counts[static_cast<int>(r)];
  return m;
}

std::vector<StrategyResult> run_all(const Plant& plant, const core::PidGains& gains,
                                    const Scenario& sc) {
  std::vector<StrategyResult> out;
  for (core::AntiWindup a : core::kAllAntiWindup) {
    StrategyResult r;
    r.trace = simulate(plant, gains, a, sc);
    r.metrics = evaluate(r.trace, sc);
    out.push_back(std::move(r));
  }
  return out;
}

}  // namespace skein::pidlab
