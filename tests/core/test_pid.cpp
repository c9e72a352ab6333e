// The PID family (eq. 10-12): hand-computed values with dt injected, each branch of eq. 11-12,
// each baseline strategy's defining property, and a saturation/finiteness sweep.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

#include "skein/core/pid.hpp"

using namespace skein::core;

namespace {
PidGains gains(double kp, double ki, double kd, AntiWindup a = AntiWindup::none) {
  PidGains g;
  g.kp = kp;
  g.ki = ki;
  g.kd = kd;
  g.anti_windup = a;
  return g;
}
}  // namespace

TEST_CASE("pid: eq. 10 P term alone is Kp*e", "[pid]") {
  PidState s;
  const auto g = gains(2.0, 0.0, 0.0);
  CHECK(pid_update(g, s, 3.0, 0.01) == Approx(6.0));
  CHECK(pid_update(g, s, -4.5, 0.01) == Approx(-9.0));
}

TEST_CASE("pid: eq. 10 I term accumulates e*dt (rectangle rule, current error)", "[pid]") {
  PidState s;
  const auto g = gains(0.0, 0.5, 0.0);
  CHECK(pid_update(g, s, 2.0, 0.1) == Approx(0.5 * 0.2));  // I = 2*0.1
  CHECK(s.integral == Approx(0.2));
  CHECK(pid_update(g, s, 4.0, 0.1) == Approx(0.5 * 0.6));   // I = 0.2 + 4*0.1
  CHECK(pid_update(g, s, -1.0, 0.2) == Approx(0.5 * 0.4));  // I = 0.6 - 0.2
}

TEST_CASE("pid: eq. 10 D term is the backward difference over dt, no kick on the first update",
          "[pid]") {
  PidState s;
  const auto g = gains(0.0, 0.0, 0.1);
  CHECK(pid_update(g, s, 1000.0, 0.01) == 0.0);  // first update: no derivative kick
  CHECK(s.initialised);
  CHECK(pid_update(g, s, 1002.0, 0.01) == Approx(0.1 * 2.0 / 0.01));
  CHECK(pid_update(g, s, 1001.0, 0.02) == Approx(0.1 * -1.0 / 0.02));
}

TEST_CASE("pid: derivative low-pass is first order with alpha = dt/(dt + 1/(2 pi fc))", "[pid]") {
  auto g = gains(0.0, 0.0, 1.0);
  g.d_cutoff_hz = 10.0;
  const double dt = 0.01;
  const double alpha = dt / (dt + 1.0 / (2.0 * M_PI * 10.0));
  PidState s;
  pid_update(g, s, 0.0, dt);
  const double d1 = alpha * 100.0;  // raw (1 - 0)/0.01 = 100
  CHECK(pid_update(g, s, 1.0, dt) == Approx(d1));
  const double d2 = d1 + alpha * (0.0 - d1);  // error constant: raw 0
  CHECK(pid_update(g, s, 1.0, dt) == Approx(d2));
  CHECK(d2 < d1);
  // Unfiltered for comparison: the full step appears at once and vanishes at once.
  PidState r;
  const auto raw = gains(0.0, 0.0, 1.0);
  pid_update(raw, r, 0.0, dt);
  CHECK(pid_update(raw, r, 1.0, dt) == Approx(100.0));
  CHECK(pid_update(raw, r, 1.0, dt) == Approx(0.0));
}

TEST_CASE("pid: output saturates to +-u_max, the unsaturated value is kept as u(t-)", "[pid]") {
  auto g = gains(10.0, 0.0, 0.0);
  g.u_max = 100.0;
  PidState s;
  CHECK(pid_update(g, s, 50.0, 0.01) == 100.0);
  CHECK(s.prev_output == Approx(500.0));
  CHECK(s.output == 100.0);
  CHECK(pid_update(g, s, -50.0, 0.01) == -100.0);
  CHECK(pid_update(g, s, 5.0, 0.01) == Approx(50.0));
}

TEST_CASE("pid: bad dt or non-finite error returns the previous output, state unchanged", "[pid]") {
  const auto g = gains(1.0, 1.0, 1.0);
  PidState s;
  const double u = pid_update(g, s, 3.0, 0.01);
  const PidState before = s;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (double dt : {0.0, -0.01, nan, inf}) CHECK(pid_update(g, s, 7.0, dt) == u);
  for (double e : {nan, inf, -inf}) CHECK(pid_update(g, s, e, 0.01) == u);
  CHECK(s.integral == before.integral);
  CHECK(s.prev_error == before.prev_error);
  CHECK(s.prev_output == before.prev_output);
  // Non-finite gains never produce a NaN output either.
  auto bad = g;
  bad.kp = nan;
  CHECK(pid_update(bad, s, 1.0, 0.01) == u);
}

TEST_CASE("pid: strategy names round trip and unknown names are rejected", "[pid]") {
  for (AntiWindup a : kAllAntiWindup) {
    const auto back = anti_windup_from_string(to_string(a));
    REQUIRE(back.has_value());
    CHECK(*back == a);
  }
  CHECK_FALSE(anti_windup_from_string("multi-type").has_value());
  CHECK_FALSE(anti_windup_from_string("").has_value());
  CHECK_FALSE(anti_windup_from_string("NONE").has_value());
  CHECK(to_string(PidRegime::frozen) == "frozen");
}

TEST_CASE("pid: check_gains names the bad field", "[pid]") {
  PidGains g = gains(1, 1, 1);
  CHECK(check_gains(g).empty());
  g.nu = 1.5;
  CHECK(check_gains(g).find("nu") != std::string::npos);
  g = gains(1, 1, 1);
  g.u_max = 0.0;
  CHECK(check_gains(g).find("u_max") != std::string::npos);
  g = gains(1, 1, 1);
  g.e_max = -1.0;
  CHECK(check_gains(g).find("e_max") != std::string::npos);
  g = gains(1, std::numeric_limits<double>::quiet_NaN(), 1);
  CHECK(check_gains(g).find("ki") != std::string::npos);
}

// eq. 11 row 1: |u(t-)| <= nu*u_max -> I += e dt.
TEST_CASE("pid: multi_type row 1 (|u(t-)| <= nu u_max) integrates the full error", "[pid]") {
  auto g = gains(1.0, 2.0, 0.0, AntiWindup::multi_type);
  g.u_max = 100.0;
  g.nu = 0.7;
  g.e_max = 1.0;
  PidState s;
  s.initialised = true;
  s.prev_output = 70.0;  // exactly on the band edge: still row 1
  const double u = pid_update(g, s, 5.0, 0.1);
  CHECK(s.regime == PidRegime::normal);
  CHECK(s.integral == Approx(0.5));  // 5 * 0.1, not clamped to e_max
  CHECK(u == Approx(1.0 * 5.0 + 2.0 * 0.5));
}

// eq. 11 row 2 + eq. 12: nu*u_max < |u(t-)| <= u_max -> I += clamp(e, +-e_max) dt.
TEST_CASE("pid: multi_type row 2 integrates the error clamped to +-e_max", "[pid]") {
  auto g = gains(1.0, 2.0, 0.0, AntiWindup::multi_type);
  g.u_max = 100.0;
  g.nu = 0.7;
  g.e_max = 1.0;
  PidState s;
  s.initialised = true;
  s.prev_output = 100.0;  // upper edge: still row 2
  s.integral = 3.0;
  double u = pid_update(g, s, 5.0, 0.1);
  CHECK(s.regime == PidRegime::limited);
  CHECK(s.integral == Approx(3.0 + 1.0 * 0.1));
  CHECK(u == Approx(5.0 + 2.0 * 3.1));
  s.prev_output = -80.0;  // the band is symmetric
  pid_update(g, s, -5.0, 0.1);
  CHECK(s.regime == PidRegime::limited);
  CHECK(s.integral == Approx(3.1 - 0.1));
  s.prev_output = 80.0;  // inside +-e_max the error passes unchanged
  pid_update(g, s, 0.4, 0.1);
  CHECK(s.integral == Approx(3.0 + 0.04));
}

// eq. 11 row 3 (typo corrected): |u(t-)| > u_max -> I frozen, u = Kp e + Kd D.
TEST_CASE("pid: multi_type row 3 (|u(t-)| > u_max) freezes I and outputs P + D only", "[pid]") {
  auto g = gains(1.0, 2.0, 0.5, AntiWindup::multi_type);
  g.u_max = 100.0;
  PidState s;
  s.initialised = true;
  s.prev_error = 4.0;
  s.prev_output = 100.5;
  s.integral = 10.0;
  const double u = pid_update(g, s, 5.0, 0.1);
  CHECK(s.regime == PidRegime::frozen);
  CHECK(s.integral == 10.0);
  CHECK(u == Approx(1.0 * 5.0 + 0.5 * (5.0 - 4.0) / 0.1));  // no Ki*I term
  // With mt_hold_integral the frozen Ki*I stays in the output; I still does not move.
  g.mt_hold_integral = true;
  PidState h;
  h.initialised = true;
  h.prev_error = 4.0;
  h.prev_output = -150.0;
  h.integral = 10.0;
  CHECK(pid_update(g, h, 5.0, 0.1) == Approx(5.0 + 5.0 + 2.0 * 10.0));
  CHECK(h.integral == 10.0);
  CHECK(h.regime == PidRegime::frozen);
}

TEST_CASE("pid: multi_type regime follows |u(t-)| through a saturating run", "[pid]") {
  auto g = gains(1.0, 1.0, 0.0, AntiWindup::multi_type);
  g.u_max = 10.0;
  g.nu = 0.5;
  PidState s;
  int seen[3] = {0, 0, 0};
  // error 20 -> unsaturated 20+ > u_max: next tick frozen; error 8 -> band; error 1 -> normal.
  for (double e : {20.0, 20.0, 8.0, 8.0, 1.0, 1.0}) {
    const double prev = std::abs(s.prev_output);
    pid_update(g, s, e, 0.01);
    const PidRegime expect = prev <= 5.0    ? PidRegime::normal
                             : prev <= 10.0 ? PidRegime::limited
                                            : PidRegime::frozen;
    CHECK(s.regime == expect);
    ++seen[static_cast<int>(s.regime)];
  }
  CHECK(seen[0] > 0);
  CHECK(seen[1] > 0);
  CHECK(seen[2] > 0);
}

TEST_CASE("pid: none integrates without bound while saturated (windup)", "[pid]") {
  auto g = gains(1.0, 1.0, 0.0, AntiWindup::none);
  g.u_max = 10.0;
  PidState s;
  for (int i = 0; i < 100; ++i) CHECK(pid_update(g, s, 50.0, 0.1) == 10.0);
  CHECK(s.integral == Approx(500.0));
  CHECK(s.regime == PidRegime::normal);
}

TEST_CASE("pid: clamp keeps |Ki I| <= i_max (0 means u_max)", "[pid]") {
  auto g = gains(0.0, 2.0, 0.0, AntiWindup::clamp);
  g.u_max = 10.0;
  g.i_max = 4.0;
  PidState s;
  for (int i = 0; i < 100; ++i) pid_update(g, s, 50.0, 0.1);
  CHECK(std::abs(g.ki * s.integral) == Approx(4.0));
  CHECK(s.regime == PidRegime::limited);
  g.i_max = 0.0;
  for (int i = 0; i < 100; ++i) pid_update(g, s, -50.0, 0.1);
  CHECK(g.ki * s.integral == Approx(-10.0));
  // Unsaturated small errors integrate normally.
  PidState t;
  pid_update(g, t, 1.0, 0.1);
  CHECK(t.integral == Approx(0.1));
  CHECK(t.regime == PidRegime::normal);
}

TEST_CASE("pid: conditional stops integrating only when saturated and pushing further", "[pid]") {
  auto g = gains(1.0, 1.0, 0.0, AntiWindup::conditional);
  g.u_max = 10.0;
  PidState s;
  s.integral = 5.0;
  pid_update(g, s, 20.0, 0.1);  // 20 + 1*(5+2) > 10 and e > 0: frozen
  CHECK(s.integral == 5.0);
  CHECK(s.regime == PidRegime::frozen);
  // Saturated negative: v' = -20 + (5 - 2) = -17 < -10 and Ki*e*v' > 0: frozen too.
  pid_update(g, s, -20.0, 0.1);
  CHECK(s.integral == 5.0);
  s.integral = 50.0;  // large positive I, negative error: v' = -2 + 49.8 > 10, e pulls back
  pid_update(g, s, -2.0, 0.1);
  CHECK(s.integral == Approx(49.8));
  CHECK(s.regime == PidRegime::normal);
}

TEST_CASE("pid: back_calculation feeds e + (kb/Ki)(u_sat - u_unsat) of the last tick", "[pid]") {
  auto g = gains(2.0, 1.0, 0.0, AntiWindup::back_calculation);
  g.u_max = 10.0;
  g.kb = 4.0;
  PidState s;
  s.initialised = true;
  s.output = 10.0;
  s.prev_output = 15.0;  // last tick saturated by 5
  pid_update(g, s, 3.0, 0.1);
  CHECK(s.integral == Approx((3.0 + (4.0 / 1.0) * (10.0 - 15.0)) * 0.1));
  CHECK(s.regime == PidRegime::limited);
  // Default kb = Ki/Kp: the integrator is fed e + (u_sat - u_unsat)/Kp.
  g.kb = 0.0;
  PidState d;
  d.initialised = true;
  d.output = 10.0;
  d.prev_output = 15.0;
  pid_update(g, d, 3.0, 0.1);
  CHECK(d.integral == Approx((3.0 + (10.0 - 15.0) / 2.0) * 0.1));
  // Without saturation it is plain integration.
  PidState n;
  pid_update(g, n, 1.0, 0.1);
  CHECK(n.integral == Approx(0.1));
  CHECK(n.regime == PidRegime::normal);
  // Saturated for a long time: the integrator stays bounded, unlike none.
  PidState w;
  for (int i = 0; i < 1000; ++i) pid_update(g, w, 50.0, 0.01);
  CHECK(std::abs(w.integral) < 50.0 * 10.0 * 0.5);
}

TEST_CASE("pid: sweep strategies x error sign x saturation: |u| <= u_max and finite", "[pid]") {
  for (AntiWindup a : kAllAntiWindup) {
    for (double sign : {1.0, -1.0}) {
      for (bool saturate : {false, true}) {
        for (bool hold : {false, true}) {
          auto g = gains(0.8, 3.0, 0.02, a);
          g.u_max = 100.0;
          g.e_max = 20.0;
          g.d_cutoff_hz = hold ? 30.0 : 0.0;
          g.mt_hold_integral = hold;
          const double amp = saturate ? 1e4 : 1.0;
          PidState s;
          for (int k = 0; k < 2000; ++k) {
            const double e = sign * amp * (k < 1000 ? 1.0 : std::cos(0.01 * k)) + 0.3 * (k % 7);
            const double u = pid_update(g, s, e, 0.001);
            REQUIRE(std::isfinite(u));
            REQUIRE(std::abs(u) <= g.u_max);
            REQUIRE(std::isfinite(s.integral));
          }
          if (saturate) CHECK(std::abs(s.output) == g.u_max);
        }
      }
    }
  }
}
