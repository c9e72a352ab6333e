// The FOPDT axis model (see axis_model.hpp).
#include "skein/core/axis_model.hpp"

#include <cmath>

namespace skein::core {

double gain_for(const AxisModel& m, double u) noexcept {
  return (u < 0.0 && m.k_neg > 0.0) ? m.k_neg : m.k;
}

void advance(const AxisModel& m, AxisState& s, double u, double h) noexcept {
  const double v_inf = gain_for(m, u) * u;
  if (!(h > 0.0)) return;
  if (!(m.tau_s > 0.0)) {
    s.v = v_inf;
    s.p += v_inf * h;
    return;
  }
  const double decay = std::exp(-h / m.tau_s);
  s.p += v_inf * h + (s.v - v_inf) * m.tau_s * (1.0 - decay);
  s.v = v_inf + (s.v - v_inf) * decay;
}

double inverse_gain(const AxisModel& m, double v) noexcept {
  const double k = (v < 0.0 && m.k_neg > 0.0) ? m.k_neg : m.k;
  return k > 0.0 ? v / k : 0.0;
}

namespace {
// The first field that makes the model unusable, as check_model()'s rule text (its value in
// `got`); nullptr when the model is usable.
const char* first_fault(const AxisModel& m, double& got) noexcept {
  if (!std::isfinite(m.k) || !(m.k > 0.0)) return got = m.k, "k must be > 0";
  if (!std::isfinite(m.k_neg) || m.k_neg < 0.0) return got = m.k_neg, "k_neg must be >= 0";
  if (!std::isfinite(m.tau_s) || m.tau_s < 0.0) return got = m.tau_s, "tau_s must be >= 0";
  if (!std::isfinite(m.delay_s) || m.delay_s < 0.0 || m.delay_s > 1.0)
    return got = m.delay_s, "delay_s must be in [0, 1]";
  return nullptr;
}
}  // namespace

bool model_usable(const AxisModel& m) noexcept {
  double got = 0.0;
  return first_fault(m, got) == nullptr;
}

std::string check_model(const AxisModel& m) {
  double got = 0.0;
  const char* fault = first_fault(m, got);
  if (fault == nullptr) return {};
  return std::string(fault) + ", got " + std::to_string(got);
}

}  // namespace skein::core
