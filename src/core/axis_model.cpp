// The FOPDT axis model (see axis_model.hpp).
#include "skein/core/axis_model.hpp"

#include <cmath>

namespace skein::core {

const AxisModel& DroneModel::axis(Axis a) const noexcept {
  switch (a) {
    case Axis::x:
      return x;
    case Axis::y:
      return y;
    case Axis::z:
      return z;
    case Axis::yaw:
      break;
  }
  return yaw;
}

AxisModel& DroneModel::axis(Axis a) noexcept {
  return const_cast<AxisModel&>(static_cast<const DroneModel&>(*this).axis(a));
}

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

std::string check_model(const AxisModel& m) {
  auto bad = [](const char* what, double v) {
    return std::string(what) + ", got " + std::to_string(v);
  };
  if (!std::isfinite(m.k) || !(m.k > 0.0)) return bad("k must be > 0", m.k);
  if (!std::isfinite(m.k_neg) || m.k_neg < 0.0) return bad("k_neg must be >= 0", m.k_neg);
  if (!std::isfinite(m.tau_s) || m.tau_s < 0.0) return bad("tau_s must be >= 0", m.tau_s);
  if (!std::isfinite(m.delay_s) || m.delay_s < 0.0 || m.delay_s > 1.0)
    return bad("delay_s must be in [0, 1]", m.delay_s);
  return {};
}

}  // namespace skein::core
