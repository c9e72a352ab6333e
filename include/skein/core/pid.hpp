// The PID family of the paper (eq. 10-12) and the anti-windup schemes it is compared with.
//
//   eq. 10:  u(t) = Kp e(t) + Ki \int_0^t e dt + Kd de/dt
//            discrete (dt injected): I_k = I_{k-1} + e_k dt            (rectangle rule)
//                                    D_k = (e_k - e_{k-1}) / dt        (backward difference,
//                                          optionally low-passed, first order, d_cutoff_hz)
//                                    v_k = Kp e_k + Ki I_k + Kd D_k    (unsaturated output)
//                                    u_k = clamp(v_k, -u_max, +u_max)  (returned)
//            D_1 = 0: no derivative kick on the first update.
//            (The paper's eq. 11 writes k_d (e(t) - e(t-1)) without /dt; with a fixed dt that is
//            the same law with k_d,paper = Kd / dt.)
//   eq. 11/12 (multi_type), chosen by the previous unsaturated output |u(t-)| = |v_{k-1}|
//            against the band nu*u_max (one accumulator I, fed e or f):
//            |u(t-)| <= nu*u_max          : I += e dt                  (normal PID)
//            nu*u_max < |u(t-)| <= u_max  : I += clamp(e, +-e_max) dt  (limited error f)
//            |u(t-)| > u_max              : I frozen, v = Kp e + Kd D  (P + D only, as eq. 11)
//            (the paper prints the third condition as "< u_max": a typo for "> u_max").
//            mt_hold_integral = true keeps Ki*I in the row-3 output (I still frozen). The printed
//            row 3 (P + D only, the default) can limit-cycle when the steady state needs a large
//            I term: v alternates between P + D (row 3) and P + D + Ki*I > u_max (row 1/2) while
//            I keeps growing; skein-pidlab --plant first_order shows it.
//   Other strategies, same P/D path and output saturation:
//     none             : I += e dt, nothing else (the "unmodified PID"; winds up).
//     clamp            : I += e dt, then |Ki I| <= i_max (i_max = 0 means u_max).
//     conditional      : (PX4 style) I += e dt unless the trial output v' = Kp e + Ki (I + e dt)
//                        + Kd D is beyond u_max and Ki e pushes further into it (same sign as v').
//     back_calculation : I += (e + (kb / Ki) (u_{k-1} - v_{k-1})) dt   (tracking, Astrom).
//                        kb [1/s] = 1/T_t; kb = 0 means the default kb = Ki / Kp, i.e. the
//                        integrator is fed e + (u_sat - u_unsat) / Kp (T_t = T_i = Kp/Ki); with
//                        Kp = 0 the default is kb = 1 /s.
//   state.regime records what the last update did to the integrator (normal / limited / frozen).
//
// Bad input: dt <= 0, non-finite dt or error, or a step that would produce a non-finite value
// (e.g. non-finite gains) returns the previous saturated output and leaves the state unchanged.
// u_max that is not > 0 (or NaN) saturates to 0. check_gains() names what is wrong in a gain set.
//
// Gains are a value struct, mutable state an explicit struct (easy to log, reset, snapshot).
// Pure and deterministic: dt is injected, nothing here reads a clock.
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace skein::core {

enum class AntiWindup { none, clamp, conditional, back_calculation, multi_type };

/// "none", "clamp", "conditional", "back_calculation", "multi_type".
std::string_view to_string(AntiWindup a) noexcept;
/// Parses a strategy name; nullopt for an unknown name.
std::optional<AntiWindup> anti_windup_from_string(std::string_view name) noexcept;
/// All strategies, in declaration order (for sweeps and tables).
inline constexpr AntiWindup kAllAntiWindup[] = {
    AntiWindup::none, AntiWindup::clamp, AntiWindup::conditional, AntiWindup::back_calculation,
    AntiWindup::multi_type};

/// What the last update did to the integrator. For multi_type these are exactly the three rows
/// of eq. 11: normal (I += e dt), limited (I += clamp(e, e_max) dt), frozen (P + D only).
/// Other strategies: clamp -> limited when the clamp bit; conditional -> frozen when integration
/// was skipped; back_calculation -> limited when the tracking term was non-zero; none -> normal.
enum class PidRegime { normal, limited, frozen };
/// "normal", "limited", "frozen".
std::string_view to_string(PidRegime r) noexcept;

struct PidGains {
  double kp = 0.0;
  double ki = 0.0;
  double kd = 0.0;
  double u_max = 100.0;           // output saturation |u| <= u_max (also the multi_type limit)
  double nu = 0.7;                // multi_type band, in (0, 1)
  double e_max = 1.0;             // multi_type error clamp for the integrated error f
  double i_max = 0.0;             // clamp: |Ki*I| <= i_max (0 means u_max)
  double kb = 0.0;                // back_calculation tracking gain [1/s] (0 means Ki/Kp, see above)
  double d_cutoff_hz = 0.0;       // derivative low-pass cut-off; 0 disables the filter
  bool mt_hold_integral = false;  // multi_type row 3: false = P + D only (eq. 11 as printed),
                                  // true = P + Ki*I_frozen + D
  AntiWindup anti_windup = AntiWindup::multi_type;
};

/// Empty when the gains are usable; otherwise a message naming the bad field, e.g.
/// "pid: nu must be in (0, 1), got 1.5". Allocates: not for the control loop.
std::string check_gains(const PidGains& g);

struct PidState {
  double integral = 0.0;                 // I (integral of the error, in error*s)
  double prev_error = 0.0;               // e_{k-1}
  double derivative = 0.0;               // (filtered) de/dt used last tick
  double prev_output = 0.0;              // u(t-): the previous *unsaturated* output (drives eq. 11)
  double output = 0.0;                   // the previous saturated output (what pid_update returned)
  PidRegime regime = PidRegime::normal;  // what the last update did to the integrator
  bool initialised = false;              // false until the first update (no derivative kick)
};

/// One PID step: updates `state` and returns the saturated output. Deterministic, cheap,
/// never allocates: control-loop safe. dt <= 0 or non-finite input returns the previous output
/// and leaves the state unchanged.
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
