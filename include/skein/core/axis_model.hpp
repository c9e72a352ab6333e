// A drone's response to its rc sticks, one axis at a time: a first-order lag with dead time
// (FOPDT) from the stick to the velocity along that axis, and the position its integral.
//
//   v'(t) = (k(u) u(t - d) - v(t)) / tau,   p'(t) = v(t)
//   k(u)  = k for u >= 0, k_neg for u < 0 (a direction asymmetry; k_neg = 0 means k_neg = k)
//
// Axes are the law's (core/formation_law.hpp): x body forward (u_x = rc b), y body left
// (u_y = -rc a), z up (u_z = rc c), yaw counter-clockwise (u_yaw = -rc d); u in rc units, k in
// m/s per rc unit (rad/s per rc unit for yaw), tau and d in seconds.
//
// advance() integrates one interval of constant effective input exactly (zero-order hold):
//   v(t+h) = v_inf + (v - v_inf) e^{-h/tau},             v_inf = k(u) u
//   p(t+h) = p + v_inf h + (v - v_inf) tau (1 - e^{-h/tau})
// Pure, cheap, allocation-free: control-loop safe.
#pragma once

#include <string>

#include "skein/core/enum_names.hpp"

namespace skein::core {

struct AxisModel {
  double k = 0.015;      // (m/s or rad/s) per rc unit, for u >= 0
  double k_neg = 0.0;    // ... for u < 0; 0 = same as k
  double tau_s = 0.4;    // velocity time constant
  double delay_s = 0.1;  // transport delay: a command acts this long after it is sent
};

enum class Axis { x, y, z, yaw };
inline constexpr Axis kAllAxes[] = {Axis::x, Axis::y, Axis::z, Axis::yaw};
inline constexpr EnumNames<Axis, 4> kAxisNames{
    {{Axis::x, "x"}, {Axis::y, "y"}, {Axis::z, "z"}, {Axis::yaw, "yaw"}}};
static_assert(covers(kAxisNames, Axis::yaw) && names_unique(kAxisNames));

/// The one of four per-axis things that belongs to `a` (one dispatch for every per-axis
/// struct). Control-loop safe.
template <typename T>
constexpr T& by_axis(Axis a, T& x, T& y, T& z, T& yaw) noexcept {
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

/// One drone: the four axes. nominal() is a Tello in slow mode as skein-sim models it by default
/// (1.5 m/s, 1.0 m/s and 1.55 rad/s at full stick; tau 0.4, 0.4, 0.15 s; 0.1 s delay).
struct DroneModel {
  AxisModel x{0.015, 0.0, 0.4, 0.1};
  AxisModel y{0.015, 0.0, 0.4, 0.1};
  AxisModel z{0.010, 0.0, 0.4, 0.1};
  AxisModel yaw{0.0155, 0.0, 0.15, 0.1};

  const AxisModel& axis(Axis a) const noexcept { return by_axis(a, x, y, z, yaw); }
  AxisModel& axis(Axis a) noexcept { return by_axis(a, x, y, z, yaw); }
};

/// The gain that applies to input u (k, or k_neg for u < 0 when set). Control-loop safe.
double gain_for(const AxisModel& m, double u) noexcept;

/// The mean of the two directions' gains (k when k_neg is unset): what one PID is tuned on.
/// Control-loop safe.
inline double mean_gain(const AxisModel& m) noexcept {
  return m.k_neg > 0.0 ? 0.5 * (m.k + m.k_neg) : m.k;
}

/// Position and velocity along one axis.
struct AxisState {
  double p = 0.0;
  double v = 0.0;
};

/// Advances `s` by h seconds with the effective (already delayed) input u held constant, exactly
/// (formula in the header comment). h <= 0 (or not finite) leaves the state; a non-positive tau
/// means no lag: v = v_inf, p += v_inf h. Control-loop safe.
void advance(const AxisModel& m, AxisState& s, double u, double h) noexcept;

/// The rc input whose steady velocity is v (the model's inverse at DC): v / k(sign v).
/// Non-positive gains give 0. Control-loop safe.
double inverse_gain(const AxisModel& m, double v) noexcept;

/// Empty when the model is usable (k > 0, k_neg >= 0, tau >= 0, 0 <= d <= 1 s, all finite);
/// otherwise a message naming the field ("k must be > 0, got -1"). Allocates: not for the loop.
std::string check_model(const AxisModel& m);

/// Whether check_model() accepts the model (same rules, no message). Control-loop safe.
bool model_usable(const AxisModel& m) noexcept;

}  // namespace skein::core
