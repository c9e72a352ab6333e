// The state predictor (core/predictor.hpp) against a simulated plant: one drone, each axis the
// FOPDT model with a true transport delay, driven at 50 Hz with varied commands. The plant keeps
// its own list of sent commands and applies each one d after it was sent, integrating exactly
// (advance(), itself checked against Euler in test_axis_model.cpp); the predictor sees only the
// CommandHistory and the state measured at t_m, and must give the plant's state at t + d.
// Also: the ring buffer, sent_at(), the early returns, and the error of a wrong model.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "skein/core/frames.hpp"
#include "skein/core/predictor.hpp"

using namespace skein::core;

namespace {

constexpr double kPeriod = 0.02;  // 50 Hz
constexpr double kPi = 3.14159265358979323846;

struct Sent {
  double t;
  AxisInputs u;
};

// The true drone: body-frame x/y about a yaw that moves only through the yaw axis, from rest.
struct Plant {
  DroneModel m;
  Vec3 p0 = Vec3(1.2, -0.4, 0.8);
  double yaw0 = 0.0;
  std::vector<Sent> sent;

  // One axis at time T: every command acts from its send time + d until the next one's.
  AxisState axis_at(Axis a, double T) const {
    const AxisModel& am = m.axis(a);
    AxisState s;
    double t = 0.0, u = 0.0;
    for (const Sent& c : sent) {
      const double on = c.t + am.delay_s;
      if (on >= T) break;
      advance(am, s, u, on - t);
      t = on;
      u = c.u.of(a);
    }
    advance(am, s, u, T - t);
    return s;
  }

  // The world-frame state at T. x/y are rotated by the yaw at T, which is exact as long as the
  // yaw does not move while x/y do (the tests keep one of the two still).
  KinematicState state_at(double T) const {
    const AxisState x = axis_at(Axis::x, T), y = axis_at(Axis::y, T);
    const AxisState z = axis_at(Axis::z, T), yaw = axis_at(Axis::yaw, T);
    KinematicState k;
    k.yaw = yaw0 + yaw.p;
    k.yaw_rate = yaw.v;
    const Vec3 dp = body_to_world(Vec3(x.p, y.p, 0.0), k.yaw);
    k.position = Vec3(p0.x() + dp.x(), p0.y() + dp.y(), p0.z() + z.p);
    k.velocity = body_to_world(Vec3(x.v, y.v, 0.0), k.yaw);
    k.velocity.z() = z.v;
    return k;
  }
};

DroneModel test_model(double d) {
  DroneModel m;
  m.x = {0.015, 0.012, 0.4, d};  // asymmetric
  m.y = {0.011, 0.0, 0.3, d};
  m.z = {0.010, 0.014, 0.5, d};
  m.yaw = {0.0155, 0.0, 0.15, d};
  return m;
}

double angle_diff(double a, double b) {
  return std::remainder(a - b, 2.0 * kPi);
}

// Runs the loop: at each tick t the state measured at t - lag is predicted to t + d and compared
// with the plant at t + d, then the tick's command is sent. `xy` commands x/y (yaw still) or
// z/yaw (x/y still). Returns the largest position error seen (for the wrong-model case).
double fly(const DroneModel& truth, const DroneModel& believed, double yaw0, double lag, bool xy,
           double tol, int ticks = 200) {
  Plant plant{truth, Vec3(1.2, -0.4, 0.8), yaw0, {}};
  CommandHistory history;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> cmd(-60.0, 60.0);
  const double d = truth.x.delay_s;
  double worst = 0.0;
  for (int i = 0; i < ticks; ++i) {
    const double t = i * kPeriod;
    if (t - lag > 0.0) {
      const double t_m = t - lag;
      const KinematicState got = predict(believed, history, plant.state_at(t_m), t_m, t + d);
      const KinematicState want = plant.state_at(t + d);
      INFO("tick " << i << " t " << t);
      worst = std::max(worst, (got.position - want.position).norm());
      if (tol > 0.0) {
        CHECK(got.position.x() == Approx(want.position.x()).margin(tol));
        CHECK(got.position.y() == Approx(want.position.y()).margin(tol));
        CHECK(got.position.z() == Approx(want.position.z()).margin(tol));
        CHECK(got.velocity.x() == Approx(want.velocity.x()).margin(tol));
        CHECK(got.velocity.y() == Approx(want.velocity.y()).margin(tol));
        CHECK(got.velocity.z() == Approx(want.velocity.z()).margin(tol));
        CHECK(angle_diff(got.yaw, want.yaw) == Approx(0.0).margin(tol));
        CHECK(got.yaw_rate == Approx(want.yaw_rate).margin(tol));
        CHECK(std::abs(got.yaw) <= kPi);
      }
    }
    // Held for a few ticks now and then, sign changes often.
    AxisInputs u;
    if (xy) {
      u.x = (i % 9 < 3) ? 0.0 : cmd(rng);
      u.y = cmd(rng);
    } else {
      u.z = cmd(rng);
      u.yaw = 0.5 * cmd(rng) + 40.0;  // mostly one way: the yaw wraps past +-pi
    }
    history.push(t, u);
    plant.sent.push_back({t, u});
  }
  return worst;
}

}  // namespace

TEST_CASE("predict gives the plant's state one delay ahead: x and y about a yaw", "[predictor]") {
  for (const double d : {0.1, 0.13}) {
    for (const double yaw0 : {0.0, 0.7, -2.4}) {
      for (const double lag : {0.0, 0.007}) {
        INFO("d " << d << " yaw " << yaw0 << " lag " << lag);
        const DroneModel m = test_model(d);
        fly(m, m, yaw0, lag, true, 1e-9);
      }
    }
  }
}

TEST_CASE("predict gives the plant's state one delay ahead: z and yaw", "[predictor]") {
  for (const double d : {0.1, 0.13}) {
    for (const double lag : {0.0, 0.007}) {
      INFO("d " << d << " lag " << lag);
      const DroneModel m = test_model(d);
      fly(m, m, 2.5, lag, false, 1e-9);
    }
  }
}

TEST_CASE("the prediction differs from the measurement (the delay is not ignored)", "[predictor]") {
  const DroneModel m = test_model(0.1);
  CommandHistory h;
  for (int i = 0; i < 20; ++i) h.push(i * kPeriod, AxisInputs{50.0, 0.0, 0.0, 0.0});
  const KinematicState x0;
  const KinematicState p = predict(m, h, x0, 0.38, 0.48);
  CHECK(p.position.x() > 0.0);
  CHECK(p.velocity.x() > 0.0);
  // Equal to the single-axis prediction.
  const AxisState ax = predict_axis(m.x, h, Axis::x, {0.0, 0.0}, 0.38, 0.48);
  CHECK(p.position.x() == Approx(ax.p));
  CHECK(p.velocity.x() == Approx(ax.v));
}

TEST_CASE("predict_axis with an empty history is the free response", "[predictor]") {
  const AxisModel m{0.015, 0.0, 0.4, 0.1};
  const CommandHistory h;
  const AxisState got = predict_axis(m, h, Axis::x, {0.3, 0.5}, 1.0, 1.25);
  AxisState want{0.3, 0.5};
  advance(m, want, 0.0, 0.25);
  CHECK(got.p == Approx(want.p).margin(1e-12));
  CHECK(got.v == Approx(want.v).margin(1e-12));
}

TEST_CASE("predict returns the measurement for t_to <= t_m", "[predictor]") {
  const DroneModel m = test_model(0.1);
  CommandHistory h;
  for (int i = 0; i < 10; ++i) h.push(i * kPeriod, AxisInputs{30.0, -20.0, 10.0, 15.0});
  KinematicState x;
  x.position = Vec3(0.1, 0.2, 0.9);
  x.velocity = Vec3(0.3, -0.1, 0.05);
  x.yaw = 0.4;
  x.yaw_rate = 0.2;
  for (const double t_to : {0.2, 0.1}) {
    const KinematicState p = predict(m, h, x, 0.2, t_to);
    CHECK(p.position == x.position);
    CHECK(p.velocity == x.velocity);
    CHECK(p.yaw == x.yaw);
    CHECK(p.yaw_rate == x.yaw_rate);
  }
}

TEST_CASE("predict returns non-finite input unchanged", "[predictor]") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const DroneModel m = test_model(0.1);
  CommandHistory h;
  for (int i = 0; i < 10; ++i) h.push(i * kPeriod, AxisInputs{30.0, -20.0, 10.0, 15.0});
  KinematicState good;
  good.position = Vec3(0.1, 0.2, 0.9);
  good.velocity = Vec3(0.3, -0.1, 0.05);
  good.yaw = 0.4;
  good.yaw_rate = 0.2;
  auto same = [](const KinematicState& a, const KinematicState& b) {
    auto eq = [](double p, double q) { return p == q || (std::isnan(p) && std::isnan(q)); };
    for (int i = 0; i < 3; ++i)
      if (!eq(a.position[i], b.position[i]) || !eq(a.velocity[i], b.velocity[i])) return false;
    return eq(a.yaw, b.yaw) && eq(a.yaw_rate, b.yaw_rate);
  };
  std::vector<KinematicState> bad(5, good);
  bad[0].position.x() = nan;
  bad[1].velocity.z() = inf;
  bad[2].yaw = nan;
  bad[3].yaw_rate = -inf;
  bad[4].position.z() = inf;
  for (const KinematicState& x : bad) CHECK(same(predict(m, h, x, 0.1, 0.2), x));
  CHECK(same(predict(m, h, good, nan, 0.2), good));
  CHECK(same(predict(m, h, good, 0.1, nan), good));
  CHECK(same(predict(m, h, good, 0.1, inf), good));
}

TEST_CASE("CommandHistory keeps the newest kCapacity commands, oldest first", "[predictor]") {
  CommandHistory h;
  CHECK(h.size() == 0);
  const std::size_t n = CommandHistory::kCapacity + 5;
  for (std::size_t i = 0; i < n; ++i)
    h.push(0.02 * static_cast<double>(i), AxisInputs{static_cast<double>(i), 0.0, 0.0, 0.0});
  REQUIRE(h.size() == CommandHistory::kCapacity);
  for (std::size_t k = 0; k < h.size(); ++k) {
    CHECK(h.inputs(k).x == static_cast<double>(k + 5));
    CHECK(h.time(k) == 0.02 * static_cast<double>(k + 5));
  }
  h.clear();
  CHECK(h.size() == 0);
  CHECK(h.sent_at(100.0).x == 0.0);
  h.push(1.0, AxisInputs{9.0, 0.0, 0.0, 0.0});
  CHECK(h.size() == 1);
  CHECK(h.inputs(0).x == 9.0);
}

TEST_CASE("sent_at gives the newest command sent at or before t, zero before any", "[predictor]") {
  CommandHistory h;
  CHECK(h.sent_at(0.0).x == 0.0);
  h.push(1.0, AxisInputs{1.0, 2.0, 3.0, 4.0});
  h.push(2.0, AxisInputs{5.0, 6.0, 7.0, 8.0});
  h.push(2.0, AxisInputs{-5.0, 0.0, 0.0, 0.0});  // same time: the later push wins
  h.push(3.0, AxisInputs{9.0, 0.0, 0.0, 0.0});
  CHECK(h.sent_at(0.99).x == 0.0);
  CHECK(h.sent_at(1.0).x == 1.0);
  CHECK(h.sent_at(1.0).yaw == 4.0);
  CHECK(h.sent_at(1.99).x == 1.0);
  CHECK(h.sent_at(2.0).x == -5.0);
  CHECK(h.sent_at(2.5).x == -5.0);
  CHECK(h.sent_at(3.0).x == 9.0);
  CHECK(h.sent_at(50.0).x == 9.0);
  // Overwritten entries are gone: before the oldest kept one there is nothing.
  CommandHistory full;
  for (std::size_t i = 0; i < CommandHistory::kCapacity + 1; ++i)
    full.push(static_cast<double>(i), AxisInputs{1.0, 0.0, 0.0, 0.0});
  CHECK(full.sent_at(0.5).x == 0.0);
  CHECK(full.sent_at(1.0).x == 1.0);
  // AxisInputs::of names the axes.
  const AxisInputs u{1.0, 2.0, 3.0, 4.0};
  CHECK(u.of(Axis::x) == 1.0);
  CHECK(u.of(Axis::y) == 2.0);
  CHECK(u.of(Axis::z) == 3.0);
  CHECK(u.of(Axis::yaw) == 4.0);
}

TEST_CASE("a wrong gain gives a bounded error proportional to the model error", "[predictor]") {
  const DroneModel truth = test_model(0.1);
  auto scaled = [&](double e) {
    DroneModel m = truth;
    for (Axis a : kAllAxes) {
      m.axis(a).k *= 1.0 + e;
      m.axis(a).k_neg *= 1.0 + e;
    }
    return m;
  };
  for (const bool xy : {true, false}) {
    INFO("xy " << xy);
    const double e20 = fly(truth, scaled(0.2), 0.7, 0.0, xy, 0.0);
    const double e10 = fly(truth, scaled(0.1), 0.7, 0.0, xy, 0.0);
    const double e05 = fly(truth, scaled(0.05), 0.7, 0.0, xy, 0.0);
    REQUIRE(e20 > 1e-4);
    CHECK(e05 < e10);
    CHECK(e10 < e20);
    // The forced response over the horizon is linear in k: the error is too.
    CHECK(e20 == Approx(2.0 * e10).epsilon(1e-6));
    CHECK(e10 == Approx(2.0 * e05).epsilon(1e-6));
    // Bounded by the gain error times the largest displacement a command can cause over d:
    // per axis 0.2 k_max u_max d, two axes.
    const double k_max = 0.015, u_max = 60.0, d = 0.1;
    CHECK(e20 <= 0.2 * k_max * u_max * d * std::sqrt(2.0));
  }
}
