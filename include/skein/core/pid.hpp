// The PID family of the paper (eq. 10-12) and the anti-windup schemes it is compared with.
//
//   eq. 10:  u(t) = Kp e(t) + Ki \int_0^t e dt + Kd de/dt
//            discrete: u_k = Kp e_k + Ki I_k + Kd (e_k - e_{k-1}) / dt, |u_k| <= u_max
//   eq. 11/12 (multi_type), chosen by the previous output |u(t-)| against the band nu*u_max:
//            |u(t-)| <= nu*u_max          : I += e dt                  (normal PID)
//            nu*u_max < |u(t-)| <= u_max  : I += clamp(e, +-e_max) dt  (limited error f)
//            |u(t-)| > u_max              : I frozen                   (P + D only)
//            (the paper prints the third condition as "< u_max": a typo for "> u_max").
//
// Gains are a value struct, mutable state an explicit struct (easy to log, reset, snapshot).
// Pure and deterministic: dt is injected, nothing here reads a clock.
#pragma once

#include <optional>
#include <string_view>

namespace skein::core {

enum class AntiWindup { none, clamp, conditional, back_calculation, multi_type };

/// "none", "clamp", "conditional", "back_calculation", "multi_type".
std::string_view to_string(AntiWindup a) noexcept;
/// Parses a strategy name; nullopt for an unknown name.
std::optional<AntiWindup> anti_windup_from_string(std::string_view name) noexcept;

struct PidGains {
  double kp = 0.0;
  double ki = 0.0;
  double kd = 0.0;
  double u_max = 100.0;       // output saturation |u| <= u_max (also the multi_type limit)
  double nu = 0.7;            // multi_type band, in (0, 1)
  double e_max = 1.0;         // multi_type error clamp for the integrated error f
  double i_max = 0.0;         // clamp: |Ki*I| <= i_max (0 means u_max)
  double kb = 0.0;            // back_calculation tracking gain (0 means 1/Kp... see pid.cpp)
  double d_cutoff_hz = 0.0;   // derivative low-pass cut-off; 0 disables the filter
  AntiWindup anti_windup = AntiWindup::multi_type;
};

struct PidState {
  double integral = 0.0;      // I (integral of the error, in error*s)
  double prev_error = 0.0;    // e_{k-1}
  double derivative = 0.0;    // (filtered) de/dt used last tick
  double prev_output = 0.0;   // u(t-): the previous *unsaturated* output (drives eq. 11)
  bool initialised = false;   // false until the first update (no derivative kick)
};

/// One PID step: updates `state` and returns the saturated output. Deterministic, cheap,
/// never allocates: control-loop safe. dt <= 0 returns the previous output unchanged.
double pid_update(const PidGains& gains, PidState& state, double error, double dt) noexcept;

/// Convenience owner of gains + state.
class Pid {
 public:
  Pid() = default;
  explicit Pid(const PidGains& g) : gains_(g) {}
  /// Control-loop safe.
  double update(double error, double dt) noexcept { return pid_update(gains_, state_, error, dt); }
  void reset() noexcept { state_ = PidState{}; }
  void set_gains(const PidGains& g) noexcept { gains_ = g; }
  const PidGains& gains() const noexcept { return gains_; }
  const PidState& state() const noexcept { return state_; }

 private:
  PidGains gains_{};
  PidState state_{};
};

}  // namespace skein::core
