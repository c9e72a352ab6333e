// SIMC tuning (see tuning.hpp).
#include "skein/core/tuning.hpp"

#include <algorithm>
#include <cmath>

namespace skein::core {
double simc_theta(const AxisModel& m, const TuningRule& r) noexcept {
  return r.predictor ? std::max(0.0, r.residual_delay_s) : m.delay_s;
}

double simc_tau_c(const AxisModel& m, const TuningRule& r) noexcept {
  return std::max(simc_theta(m, r), r.closed_loop_s);
}

PidGains simc_gains(const AxisModel& m, const TuningRule& r, const PidGains& base) noexcept {
  if (!model_usable(m)) return base;
  const double theta = simc_theta(m, r), tau_c = simc_tau_c(m, r);
  if (!(tau_c + theta > 0.0)) return base;
  // Asymmetric gains: tune on the mean gain (both directions share one PID).
  const double k = mean_gain(m);
  const double kc = 1.0 / (k * (tau_c + theta));
  const double tau_i = 4.0 * (tau_c + theta);
  const double tau_d = m.tau_s;
  PidGains g = base;
  g.kp = kc * (1.0 + tau_d / tau_i);
  g.ki = kc / tau_i;
  g.kd = kc * tau_d;
  return g;
}

}  // namespace skein::core
