// The FOPDT axis model (core/axis_model.hpp): advance() against a fine forward-Euler integration
// of v' = (k(u) u - v) / tau, p' = v; its edge cases (tau = 0, h <= 0); composition of steps;
// inverse_gain() as the DC inverse of gain_for(); check_model()'s message for each bad field.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <string>

#include "skein/core/axis_model.hpp"

using namespace skein::core;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// Forward Euler of the ODE with n steps over h (the reference: shares nothing with advance()).
AxisState euler(const AxisModel& m, AxisState s, double u, double h, int n = 400000) {
  const double k = (u < 0.0 && m.k_neg > 0.0) ? m.k_neg : m.k;
  const double dt = h / n;
  for (int i = 0; i < n; ++i) {
    const double dv = (k * u - s.v) / m.tau_s;
    s.p += s.v * dt;
    s.v += dv * dt;
  }
  return s;
}

AxisState advanced(const AxisModel& m, AxisState s, double u, double h) {
  advance(m, s, u, h);
  return s;
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

}  // namespace

TEST_CASE("advance matches a fine Euler integration of the FOPDT ODE", "[axis_model]") {
  struct Case {
    AxisModel m;
    AxisState s0;
    double u, h;
  };
  const Case cases[] = {
      {{0.015, 0.0, 0.4, 0.1}, {0.0, 0.0}, 50.0, 0.5},
      {{0.015, 0.0, 0.4, 0.1}, {1.0, 0.3}, -40.0, 0.3},     // k_neg = 0: k for u < 0 too
      {{0.010, 0.02, 0.25, 0.1}, {-0.5, 0.2}, -30.0, 0.4},  // k_neg used for u < 0
      {{0.010, 0.02, 0.25, 0.1}, {0.2, -0.4}, 70.0, 0.2},   // ... and k for u > 0
      {{0.0155, 0.0, 0.15, 0.1}, {2.0, 1.0}, 0.0, 0.6},     // free decay
      {{0.03, 0.0, 1.2, 0.1}, {0.0, -0.1}, 100.0, 1.5},     // slow axis, long step
  };
  for (const Case& c : cases) {
    INFO("k " << c.m.k << " k_neg " << c.m.k_neg << " tau " << c.m.tau_s << " u " << c.u << " h "
              << c.h);
    const AxisState want = euler(c.m, c.s0, c.u, c.h);
    const AxisState got = advanced(c.m, c.s0, c.u, c.h);
    CHECK(got.p == Approx(want.p).margin(1e-5));
    CHECK(got.v == Approx(want.v).margin(1e-5));
  }
}

TEST_CASE("advance uses k_neg for negative input only when it is set", "[axis_model]") {
  const AxisModel asym{0.01, 0.03, 0.3, 0.1};
  const AxisModel sym{0.01, 0.0, 0.3, 0.1};
  // Long enough to reach steady state: v -> k(u) u.
  CHECK(advanced(asym, {}, -20.0, 30.0).v == Approx(0.03 * -20.0));
  CHECK(advanced(asym, {}, 20.0, 30.0).v == Approx(0.01 * 20.0));
  CHECK(advanced(sym, {}, -20.0, 30.0).v == Approx(0.01 * -20.0));
  CHECK(gain_for(asym, -1.0) == 0.03);
  CHECK(gain_for(asym, 1.0) == 0.01);
  CHECK(gain_for(asym, 0.0) == 0.01);
  CHECK(gain_for(sym, -1.0) == 0.01);
}

TEST_CASE("advance with tau = 0 has no lag", "[axis_model]") {
  for (const double tau : {0.0, -0.2}) {
    INFO("tau " << tau);
    const AxisModel m{0.02, 0.04, tau, 0.1};
    const AxisState a = advanced(m, {1.0, 5.0}, 25.0, 0.3);
    CHECK(a.v == Approx(0.02 * 25.0));
    CHECK(a.p == Approx(1.0 + 0.02 * 25.0 * 0.3));
    const AxisState b = advanced(m, {1.0, 5.0}, -25.0, 0.3);
    CHECK(b.v == Approx(0.04 * -25.0));
    CHECK(b.p == Approx(1.0 - 0.04 * 25.0 * 0.3));
  }
}

TEST_CASE("advance with h <= 0 or a non-finite h leaves the state", "[axis_model]") {
  for (const AxisModel& m : {AxisModel{0.015, 0.0, 0.4, 0.1}, AxisModel{0.015, 0.0, 0.0, 0.1}}) {
    for (const double h : {0.0, -0.1, kNaN}) {
      INFO("tau " << m.tau_s << " h " << h);
      const AxisState s = advanced(m, {0.7, -0.2}, 60.0, h);
      CHECK(s.p == 0.7);
      CHECK(s.v == -0.2);
    }
  }
}

TEST_CASE("advance composes: h1 then h2 equals h1 + h2", "[axis_model]") {
  const AxisModel m{0.012, 0.018, 0.35, 0.1};
  for (const double u : {45.0, -45.0, 0.0}) {
    for (const double h1 : {0.013, 0.2, 0.7}) {
      for (const double h2 : {0.02, 0.31}) {
        INFO("u " << u << " h1 " << h1 << " h2 " << h2);
        const AxisState s0{0.4, -0.3};
        const AxisState two = advanced(m, advanced(m, s0, u, h1), u, h2);
        const AxisState one = advanced(m, s0, u, h1 + h2);
        CHECK(two.p == Approx(one.p).margin(1e-12));
        CHECK(two.v == Approx(one.v).margin(1e-12));
      }
    }
  }
}

TEST_CASE("inverse_gain is the DC inverse of the gain, for both signs", "[axis_model]") {
  const AxisModel asym{0.015, 0.011, 0.4, 0.1};
  const AxisModel sym{0.015, 0.0, 0.4, 0.1};
  for (const AxisModel& m : {asym, sym}) {
    for (const double v : {0.8, -0.8, 0.05, -1.3}) {
      INFO("k_neg " << m.k_neg << " v " << v);
      const double u = inverse_gain(m, v);
      CHECK((u > 0.0) == (v > 0.0));
      CHECK(gain_for(m, u) * u == Approx(v));
      // And the model driven with it settles at v.
      CHECK(advanced(m, {}, u, 40.0).v == Approx(v));
    }
  }
  CHECK(inverse_gain(asym, -0.5) == Approx(-0.5 / 0.011));
  CHECK(inverse_gain(asym, 0.5) == Approx(0.5 / 0.015));
  CHECK(inverse_gain(asym, 0.0) == 0.0);
  CHECK(inverse_gain(AxisModel{0.0, 0.0, 0.4, 0.1}, 0.5) == 0.0);
  CHECK(inverse_gain(AxisModel{-0.01, 0.0, 0.4, 0.1}, 0.5) == 0.0);
}

TEST_CASE("check_model accepts usable models, boundaries included", "[axis_model]") {
  const DroneModel nominal;
  for (Axis a : kAllAxes) CHECK(check_model(nominal.axis(a)).empty());
  CHECK(check_model({0.01, 0.0, 0.0, 0.0}).empty());
  CHECK(check_model({0.01, 0.02, 2.0, 1.0}).empty());
}

TEST_CASE("check_model names each bad field", "[axis_model]") {
  struct Case {
    AxisModel m;
    const char* field;
  };
  const Case cases[] = {
      {{0.0, 0.0, 0.4, 0.1}, "k must be > 0"},
      {{-1.0, 0.0, 0.4, 0.1}, "k must be > 0"},
      {{kNaN, 0.0, 0.4, 0.1}, "k must be > 0"},
      {{kInf, 0.0, 0.4, 0.1}, "k must be > 0"},
      {{0.01, -0.01, 0.4, 0.1}, "k_neg must be >= 0"},
      {{0.01, kNaN, 0.4, 0.1}, "k_neg must be >= 0"},
      {{0.01, 0.0, -0.1, 0.1}, "tau_s must be >= 0"},
      {{0.01, 0.0, kInf, 0.1}, "tau_s must be >= 0"},
      {{0.01, 0.0, 0.4, -0.01}, "delay_s must be in [0, 1]"},
      {{0.01, 0.0, 0.4, 1.5}, "delay_s must be in [0, 1]"},
      {{0.01, 0.0, 0.4, kNaN}, "delay_s must be in [0, 1]"},
  };
  for (const Case& c : cases) {
    const std::string msg = check_model(c.m);
    INFO(msg);
    CHECK(contains(msg, c.field));
    CHECK(contains(msg, ", got "));
  }
  // The value is in the message.
  CHECK(contains(check_model({-1.0, 0.0, 0.4, 0.1}), "got -1"));
  CHECK(contains(check_model({0.01, 0.0, 0.4, 1.5}), "got 1.5"));
  // k's message is not mistaken for k_neg's.
  CHECK_FALSE(contains(check_model({-1.0, 0.0, 0.4, 0.1}), "k_neg"));
}
