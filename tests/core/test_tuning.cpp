// SIMC auto tuning (core/tuning.hpp): the gains against the rule written out here, the fields
// kept from the base gains, the models refused, and one closed loop: the tuned PID on the FOPDT
// position plant with its dead time settles a step without much overshoot.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstddef>
#include <deque>
#include <limits>
#include <utility>
#include <vector>

#include "skein/core/tuning.hpp"

using namespace skein::core;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Expected {
  double kp, ki, kd;
};

// Skogestad 2003, integrating process with lag: K_c = 1 / (k (tau_c + theta)),
// tau_I = 4 (tau_c + theta), tau_D = tau; parallel form Kp = K_c (1 + tau_D / tau_I),
// Ki = K_c / tau_I, Kd = K_c tau_D.
Expected simc(double k, double tau, double theta, double tau_c) {
  const double kc = 1.0 / (k * (tau_c + theta));
  const double ti = 4.0 * (tau_c + theta);
  return {kc * (1.0 + tau / ti), kc / ti, kc * tau};
}

PidGains base_gains() {
  PidGains b;
  b.kp = 1.0;
  b.ki = 2.0;
  b.kd = 3.0;
  b.u_max = 60.0;
  b.nu = 0.55;
  b.e_max = 0.3;
  b.i_max = 7.0;
  b.kb = 2.5;
  b.d_cutoff_hz = 5.0;
  b.mt_hold_integral = true;
  b.anti_windup = AntiWindup::clamp;
  return b;
}

}  // namespace

TEST_CASE("simc_gains follows the SIMC rule", "[tuning]") {
  struct Case {
    AxisModel m;
    TuningRule rule;
    double theta, tau_c;  // what the rule must make of it
  };
  const Case cases[] = {
      // Predictor on: theta is the residual delay; closed_loop_s above it sets tau_c.
      {{0.015, 0.0, 0.4, 0.1}, {0.3, 0.02, true}, 0.02, 0.3},
      // Predictor on, closed_loop_s below theta: tau_c = theta.
      {{0.010, 0.0, 0.5, 0.12}, {0.01, 0.04, true}, 0.04, 0.04},
      // Predictor off: theta is the model's delay.
      {{0.015, 0.0, 0.4, 0.1}, {0.3, 0.02, false}, 0.1, 0.3},
      {{0.0155, 0.0, 0.15, 0.2}, {0.05, 0.02, false}, 0.2, 0.2},
      // No lag: no derivative.
      {{0.02, 0.0, 0.0, 0.1}, {0.3, 0.02, false}, 0.1, 0.3},
  };
  for (const Case& c : cases) {
    INFO("k " << c.m.k << " tau " << c.m.tau_s << " d " << c.m.delay_s << " predictor "
              << c.rule.predictor << " closed_loop_s " << c.rule.closed_loop_s);
    CHECK(simc_theta(c.m, c.rule) == Approx(c.theta));
    CHECK(simc_tau_c(c.m, c.rule) == Approx(c.tau_c));
    const Expected want = simc(c.m.k, c.m.tau_s, c.theta, c.tau_c);
    const PidGains g = simc_gains(c.m, c.rule, base_gains());
    CHECK(g.kp == Approx(want.kp));
    CHECK(g.ki == Approx(want.ki));
    CHECK(g.kd == Approx(want.kd));
  }
}

TEST_CASE("simc_gains keeps every other field of base", "[tuning]") {
  const PidGains b = base_gains();
  const PidGains g = simc_gains({0.015, 0.0, 0.4, 0.1}, TuningRule{}, b);
  CHECK(g.kp != b.kp);
  CHECK(g.u_max == b.u_max);
  CHECK(g.nu == b.nu);
  CHECK(g.e_max == b.e_max);
  CHECK(g.i_max == b.i_max);
  CHECK(g.kb == b.kb);
  CHECK(g.d_cutoff_hz == b.d_cutoff_hz);
  CHECK(g.mt_hold_integral == b.mt_hold_integral);
  CHECK(g.anti_windup == b.anti_windup);
}

TEST_CASE("simc_gains returns base for a model check_model refuses", "[tuning]") {
  const PidGains b = base_gains();
  const AxisModel bad[] = {
      {0.0, 0.0, 0.4, 0.1},   {-0.01, 0.0, 0.4, 0.1}, {kNaN, 0.0, 0.4, 0.1},
      {0.01, 0.0, -1.0, 0.1}, {0.01, 0.0, kNaN, 0.1}, {0.01, 0.0, 0.4, kNaN},
      {0.01, 0.0, 0.4, 1.5},  {0.01, 0.0, 0.4, -0.1}, {0.01, -0.01, 0.4, 0.1},
      {0.01, kNaN, 0.4, 0.1},
  };
  for (const AxisModel& m : bad) {
    INFO("k " << m.k << " k_neg " << m.k_neg << " tau " << m.tau_s << " d " << m.delay_s);
    REQUIRE_FALSE(check_model(m).empty());
    for (const bool predictor : {true, false}) {
      const PidGains g = simc_gains(m, TuningRule{0.3, 0.02, predictor}, b);
      CHECK(g.kp == b.kp);
      CHECK(g.ki == b.ki);
      CHECK(g.kd == b.kd);
    }
  }
  // A rule that leaves tau_c + theta at 0 cannot be tuned either.
  const PidGains g = simc_gains({0.01, 0.0, 0.4, 0.1}, TuningRule{0.0, 0.0, true}, b);
  CHECK(g.kp == b.kp);
}

TEST_CASE("simc_gains tunes an asymmetric axis on the mean gain", "[tuning]") {
  const TuningRule rule{0.3, 0.02, true};
  const PidGains b = base_gains();
  const PidGains asym = simc_gains({0.01, 0.02, 0.4, 0.1}, rule, b);
  const PidGains mean = simc_gains({0.015, 0.0, 0.4, 0.1}, rule, b);
  CHECK(asym.kp == Approx(mean.kp));
  CHECK(asym.ki == Approx(mean.ki));
  CHECK(asym.kd == Approx(mean.kd));
  const Expected want = simc(0.015, 0.4, 0.02, 0.3);
  CHECK(asym.kp == Approx(want.kp));
}

namespace {

struct StepResponse {
  double peak = 0.0;            // highest position
  double low_after_peak = 0.0;  // lowest position after the peak
  int crossings = 0;            // times the position crossed the setpoint
  double settled_s = 0.0;       // last time outside the 5 % band
  double final_error = 0.0;
};

// The tuned PID (anti_windup none, no saturation) at 50 Hz on the FOPDT position plant, each
// command acting d after it is sent, for a step of `step` m.
StepResponse step_response(const AxisModel& m, const TuningRule& rule, double step,
                           double duration) {
  constexpr double kDt = 0.02;
  PidGains base;
  base.anti_windup = AntiWindup::none;
  base.u_max = 1e6;
  const PidGains g = simc_gains(m, rule, base);
  PidState pid;
  AxisState plant;
  std::deque<std::pair<double, double>> in_flight;  // (acts at, u)
  double u_now = 0.0;
  std::vector<double> p;
  for (int i = 0; i * kDt < duration; ++i) {
    const double t = i * kDt;
    in_flight.emplace_back(t + m.delay_s, pid_update(g, pid, step - plant.p, kDt));
    // To the next tick, switching the input as each command arrives.
    double s = t;
    const double end = t + kDt;
    while (s < end) {
      double next = end;
      if (!in_flight.empty()) next = std::min(end, std::max(s, in_flight.front().first));
      advance(m, plant, u_now, next - s);
      s = next;
      while (!in_flight.empty() && in_flight.front().first <= s) {
        u_now = in_flight.front().second;
        in_flight.pop_front();
      }
    }
    p.push_back(plant.p);
  }
  StepResponse r;
  std::size_t at_peak = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p[i] > p[at_peak]) at_peak = i;
    if (i > 0 && (p[i - 1] - step) * (p[i] - step) < 0.0) ++r.crossings;
    if (std::abs(p[i] - step) > 0.05 * step) r.settled_s = static_cast<double>(i + 1) * kDt;
  }
  r.peak = p[at_peak];
  r.low_after_peak = *std::min_element(p.begin() + static_cast<std::ptrdiff_t>(at_peak), p.end());
  r.final_error = std::abs(p.back() - step);
  return r;
}

}  // namespace

// SIMC's integrating-process rule answers a setpoint step with one overshoot and a slow return
// (the PI zero at -1/tau_I is slower than the closed-loop poles). Without dead time the closed
// loop is (1 + 4Ts) / (1 + 2Ts)^2 with T = tau_c + theta: overshoot e^-2 = 13.5 %, inside 5 %
// after ~9 T. The dead time adds to the overshoot (22-37 % for these plants with theta = d).
TEST_CASE("the SIMC-tuned PID settles a step on the delayed FOPDT plant", "[tuning]") {
  constexpr double kStep = 0.3;
  for (const AxisModel& m : {AxisModel{0.015, 0.0, 0.4, 0.1}, AxisModel{0.010, 0.0, 0.25, 0.15},
                             AxisModel{0.0155, 0.0, 0.15, 0.1}}) {
    for (const double closed_loop_s : {0.05, 0.3}) {
      const TuningRule rule{closed_loop_s, 0.02, false};  // predictor off: theta = d
      REQUIRE(simc_theta(m, rule) == m.delay_s);
      const double T = simc_tau_c(m, rule) + simc_theta(m, rule);
      const StepResponse r = step_response(m, rule, kStep, 20.0 * T);
      INFO("k " << m.k << " tau " << m.tau_s << " d " << m.delay_s << " closed_loop_s "
                << closed_loop_s << ": peak " << r.peak << ", low after it " << r.low_after_peak
                << ", " << r.crossings << " crossings, settled after " << r.settled_s
                << " s = " << r.settled_s / T << " T");
      CHECK(r.peak > kStep);                           // it gets there
      CHECK(r.peak < 1.4 * kStep);                     // one bounded overshoot
      CHECK(r.crossings == 1);                         // no oscillation:
      CHECK(r.low_after_peak > (1.0 - 1e-3) * kStep);  // it does not swing back below
      CHECK(r.settled_s < 14.0 * T);
      CHECK(r.final_error < 0.01 * kStep);
    }
  }
}

TEST_CASE("with only the predictor's residual delay the SIMC step overshoots < 25 %", "[tuning]") {
  constexpr double kStep = 0.3;
  for (const AxisModel& m : {AxisModel{0.015, 0.0, 0.4, 0.0}, AxisModel{0.0155, 0.0, 0.15, 0.0}}) {
    for (const double closed_loop_s : {0.1, 0.3}) {
      // The plant's dead time is what the predictor leaves: the 50 Hz sampling (theta 0.02).
      const TuningRule rule{closed_loop_s, 0.02, true};
      const double T = simc_tau_c(m, rule) + simc_theta(m, rule);
      const StepResponse r = step_response(m, rule, kStep, 30.0 * T);
      INFO("k " << m.k << " tau " << m.tau_s << " closed_loop_s " << closed_loop_s << ": peak "
                << r.peak << ", settled after " << r.settled_s / T << " T");
      CHECK(r.peak > 1.05 * kStep);  // SIMC's own overshoot, not a sluggish loop
      CHECK(r.peak < 1.25 * kStep);
      CHECK(r.crossings == 1);
      CHECK(r.settled_s < 20.0 * T);  // the 50 Hz loop's own lag slows the tail
      CHECK(r.final_error < 0.01 * kStep);
    }
  }
}
