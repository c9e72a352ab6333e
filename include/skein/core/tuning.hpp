// Automatic PID tuning from a drone's identified model (control.tuning: auto).
//
// Rule: SIMC (Skogestad, "Simple analytic rules for model reduction and PID controller tuning",
// J. Process Control 13, 2003), for the position loop of an axis, whose plant from the stick u to
// the position is an integrator with a lag and a dead time:
//     G(s) = k e^{-theta s} / (s (tau s + 1))
// SIMC's rule for this "integrating process with lag" (its Table 1, with tau_2 = tau) is a series
// PID
//     K_c = 1 / (k (tau_c + theta)),   tau_I = 4 (tau_c + theta),   tau_D = tau
// where tau_c is the desired closed-loop time constant (SIMC's recommendation for tight control
// is tau_c = theta). Converted to the parallel form of eq. 10 (u = Kp e + Ki int e + Kd de/dt):
//     Kp = K_c (1 + tau_D / tau_I),   Ki = K_c / tau_I,   Kd = K_c tau_D
// theta is the dead time the feedback still sees: the model's delay d without the predictor
// (core/predictor.hpp); with it, only what the predictor cannot remove (one loop period, half
// of it for the zero-order hold and half for the sampling; TuningRule::residual_delay_s).
// tau_c = max(theta, closed_loop_s): closed_loop_s bounds how tight the loop is made, against
// noise and the model's error.
// The anti-windup scheme, u_max, nu, e_max, i_max, kb and the derivative filter are taken from
// the manual gains: auto tuning sets kp, ki and kd only, inside the multi-type anti-windup of
// eq. 11-12.
// Pure and cheap: may run in the loop (it does not: gains are derived when a config loads).
#pragma once

#include "skein/core/axis_model.hpp"
#include "skein/core/pid.hpp"

namespace skein::core {

struct TuningRule {
  double closed_loop_s = 0.3;      // the smallest tau_c (s)
  double residual_delay_s = 0.02;  // theta with the predictor on (s)
  bool predictor = true;           // theta = residual_delay_s (on) or the model's delay (off)
};

/// The SIMC gains (header comment) for one axis; `base` supplies every field but kp, ki, kd.
/// A model that fails check_model() returns `base` unchanged. Control-loop safe.
PidGains simc_gains(const AxisModel& m, const TuningRule& rule, const PidGains& base) noexcept;

/// theta and tau_c of the rule for a model (for tests and the status). Control-loop safe.
double simc_theta(const AxisModel& m, const TuningRule& rule) noexcept;
double simc_tau_c(const AxisModel& m, const TuningRule& rule) noexcept;

}  // namespace skein::core
