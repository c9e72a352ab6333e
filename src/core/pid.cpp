// The PID family, eq. 10-12 of the paper. See include/skein/core/pid.hpp for the exact laws.
#include "skein/core/pid.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace skein::core {

std::string_view to_string(AntiWindup a) noexcept {
  switch (a) {
    case AntiWindup::none:
      return "none";
    case AntiWindup::clamp:
      return "clamp";
    case AntiWindup::conditional:
      return "conditional";
    case AntiWindup::back_calculation:
      return "back_calculation";
    case AntiWindup::multi_type:
      return "multi_type";
  }
  return "unknown";
}

std::optional<AntiWindup> anti_windup_from_string(std::string_view name) noexcept {
  for (AntiWindup a : kAllAntiWindup) {
    if (to_string(a) == name) return a;
  }
  return std::nullopt;
}

std::string_view to_string(PidRegime r) noexcept {
  switch (r) {
    case PidRegime::normal:
      return "normal";
    case PidRegime::limited:
      return "limited";
    case PidRegime::frozen:
      return "frozen";
  }
  return "unknown";
}

namespace {
std::string bad(const char* what, double v) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "pid: %s, got %g", what, v);
  return buf;
}
}  // namespace

std::string check_gains(const PidGains& g) {
  if (!std::isfinite(g.kp)) return bad("kp must be finite", g.kp);
  if (!std::isfinite(g.ki)) return bad("ki must be finite", g.ki);
  if (!std::isfinite(g.kd)) return bad("kd must be finite", g.kd);
  if (!std::isfinite(g.u_max) || g.u_max <= 0.0)
    return bad("u_max must be finite and > 0", g.u_max);
  if (!(g.nu > 0.0 && g.nu < 1.0)) return bad("nu must be in (0, 1)", g.nu);
  if (!std::isfinite(g.e_max) || g.e_max <= 0.0)
    return bad("e_max must be finite and > 0", g.e_max);
  if (!std::isfinite(g.i_max) || g.i_max < 0.0)
    return bad("i_max must be finite and >= 0", g.i_max);
  if (!std::isfinite(g.kb) || g.kb < 0.0) return bad("kb must be finite and >= 0", g.kb);
  if (!std::isfinite(g.d_cutoff_hz) || g.d_cutoff_hz < 0.0)
    return bad("d_cutoff_hz must be finite and >= 0", g.d_cutoff_hz);
  if (to_string(g.anti_windup) == "unknown")
    return bad("anti_windup is not a known strategy", static_cast<double>(g.anti_windup));
  return {};
}

// Control-loop safe: no allocation, lock, log or block.
double pid_update(const PidGains& g, PidState& s, double error, double dt) noexcept {
  if (!(dt > 0.0) || !std::isfinite(dt) || !std::isfinite(error)) return s.output;
  const double u_max = (g.u_max > 0.0) ? g.u_max : 0.0;  // NaN or <= 0: output pinned to 0
  auto sat = [u_max](double v) { return std::clamp(v, -u_max, u_max); };

  // Derivative: backward difference, optional first-order low-pass; none on the first update.
  double d = 0.0;
  if (s.initialised) {
    const double raw = (error - s.prev_error) / dt;
    if (g.d_cutoff_hz > 0.0) {
      const double rc = 1.0 / (2.0 * M_PI * g.d_cutoff_hz);
      const double alpha = dt / (dt + rc);
      d = s.derivative + alpha * (raw - s.derivative);
    } else {
      d = raw;
    }
  }
  const double pd = g.kp * error + g.kd * d;

  double integral = s.integral;
  PidRegime regime = PidRegime::normal;
  bool use_integral = true;
  switch (g.anti_windup) {
    case AntiWindup::none:
      integral += error * dt;
      break;
    case AntiWindup::clamp: {
      integral += error * dt;
      if (g.ki != 0.0) {
        const double lim = ((g.i_max > 0.0) ? g.i_max : u_max) / std::abs(g.ki);
        if (std::abs(integral) > lim) {
          integral = std::clamp(integral, -lim, lim);
          regime = PidRegime::limited;
        }
      }
      break;
    }
    case AntiWindup::conditional: {
      const double trial = pd + g.ki * (integral + error * dt);
      if (std::abs(trial) > u_max && g.ki * error * trial > 0.0) {
        regime = PidRegime::frozen;  // saturated and integrating would push further in
      } else {
        integral += error * dt;
      }
      break;
    }
    case AntiWindup::back_calculation: {
      double fed = error;
      if (g.ki != 0.0) {
        const double kb = (g.kb > 0.0) ? g.kb : ((g.kp != 0.0) ? std::abs(g.ki / g.kp) : 1.0);
        const double track = s.output - s.prev_output;  // u_sat - u_unsat of the last tick
        if (track != 0.0) {
          fed += (kb / g.ki) * track;
          regime = PidRegime::limited;
        }
      }
      integral += fed * dt;
      break;
    }
    case AntiWindup::multi_type: {
      // eq. 11: the regime is chosen by the previous unsaturated output u(t-).
      const double prev = std::abs(s.prev_output);
      if (prev <= g.nu * u_max) {
        integral += error * dt;  // row 1: normal PID
      } else if (prev <= u_max) {
        integral += std::clamp(error, -g.e_max, g.e_max) * dt;  // row 2 + eq. 12: f clamped
        regime = PidRegime::limited;
      } else {
        use_integral = g.mt_hold_integral;  // row 3: integrator frozen; P + D only as printed
        regime = PidRegime::frozen;
      }
      break;
    }
  }

  const double v = use_integral ? pd + g.ki * integral : pd;
  if (!std::isfinite(v) || !std::isfinite(integral) || !std::isfinite(d)) return s.output;
  const double u = sat(v);
  s.integral = integral;
  s.prev_error = error;
  s.derivative = d;
  s.prev_output = v;
  s.output = u;
  s.regime = regime;
  s.initialised = true;
  return u;
}

}  // namespace skein::core
