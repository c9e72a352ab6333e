// World dynamics: rc signs in the world for a yawed drone, the first-order time constant, the
// transport delay, gusts, takeoff/land/emergency profiles, ground contact and downwash.
#include <catch2/catch.hpp>

#include <cmath>

#include "skein/sim/world.hpp"

using skein::core::Vec3;
using skein::sim::Dynamics;
using skein::sim::Motor;
using skein::sim::Rc;
using skein::sim::World;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDt = 0.005;

/// A world with one drone hovering at 1 m with the given yaw.
World hovering(double yaw, Dynamics d = {}) {
  World w(1, d);
  w.body(0).motor = Motor::flying;
  w.body(0).pos = Vec3(0, 0, 1.0);
  w.body(0).yaw = yaw;
  return w;
}

void run(World& w, double& t, double seconds) {
  const int n = static_cast<int>(std::lround(seconds / kDt));
  for (int k = 0; k < n; ++k) {
    t += kDt;
    w.step(kDt, t);
  }
}

}  // namespace

TEST_CASE("rc channels move a yawed drone the right way in the world") {
  const double yaw = 60.0 * kPi / 180.0;  // CCW from +x
  const Vec3 fwd(std::cos(yaw), std::sin(yaw), 0), right(std::sin(yaw), -std::cos(yaw), 0);
  struct Case {
    Rc rc;
    Vec3 dir;
  };
  const Case cases[] = {{{0, 50, 0, 0}, fwd},           {{0, -50, 0, 0}, -fwd},
                        {{50, 0, 0, 0}, right},         {{-50, 0, 0, 0}, -right},
                        {{0, 0, 50, 0}, Vec3::UnitZ()}, {{0, 0, -50, 0}, -Vec3::UnitZ()}};
  for (const auto& c : cases) {
    World w = hovering(yaw);
    double t = 0;
    w.set_rc(0, c.rc, t);
    run(w, t, 0.5);
    const Vec3 moved = w.body(0).pos - Vec3(0, 0, 1.0);
    CAPTURE(c.rc.a, c.rc.b, c.rc.c, moved.transpose());
    REQUIRE(moved.norm() > 0.05);
    CHECK(moved.normalized().dot(c.dir) > 0.999);
    CHECK(std::abs(w.body(0).yaw - yaw) < 1e-9);
  }
  SECTION("d > 0 turns clockwise seen from above (yaw falls), d < 0 counter-clockwise") {
    World w = hovering(yaw);
    double t = 0;
    w.set_rc(0, {0, 0, 0, 50}, t);
    run(w, t, 0.5);
    CHECK(w.body(0).yaw < yaw - 0.1);
    CHECK((w.body(0).pos - Vec3(0, 0, 1)).norm() < 1e-9);
    World w2 = hovering(yaw);
    t = 0;
    w2.set_rc(0, {0, 0, 0, -50}, t);
    run(w2, t, 0.5);
    CHECK(w2.body(0).yaw > yaw + 0.1);
  }
}

TEST_CASE("first-order velocity response reaches 63 % of k*rc/100 after tau") {
  Dynamics d;
  d.delay_s = 0.0;
  d.max_acc_xy = 1e9;  // no acceleration limit: the pure first-order response
  d.tau_xy_s = 0.4;
  d.full_stick_xy_mps = 1.5;
  World w = hovering(0.0, d);
  double t = 0;
  w.set_rc(0, {0, 40, 0, 0}, t);
  const double v_ss = 1.5 * 0.4;
  run(w, t, d.tau_xy_s);
  CHECK(w.body(0).vel.x() / v_ss == Approx(1.0 - std::exp(-1.0)).epsilon(0.02));
  run(w, t, 2 * d.tau_xy_s);
  CHECK(w.body(0).vel.x() / v_ss == Approx(1.0 - std::exp(-3.0)).epsilon(0.02));
  run(w, t, 10 * d.tau_xy_s);
  CHECK(w.body(0).vel.x() == Approx(v_ss).epsilon(1e-3));
  SECTION("the acceleration limit caps the initial slope") {
    Dynamics dl = d;
    dl.max_acc_xy = 0.5;
    World wl = hovering(0.0, dl);
    double tl = 0;
    wl.set_rc(0, {0, 100, 0, 0}, tl);
    run(wl, tl, 0.2);
    CHECK(wl.body(0).vel.x() == Approx(0.5 * 0.2).epsilon(0.03));
  }
}

TEST_CASE("rc takes effect only after the transport delay") {
  Dynamics d;
  d.delay_s = 0.1;
  World w = hovering(0.0, d);
  double t = 0;
  w.set_rc(0, {0, 100, 0, 0}, t);
  run(w, t, 0.09);
  CHECK(w.body(0).vel.norm() == 0.0);
  run(w, t, 0.03);
  CHECK(w.body(0).vel.x() > 0.0);
  SECTION("rc is latched: it stays in effect with no further command") {
    run(w, t, 3.0);
    CHECK(w.body(0).vel.x() == Approx(d.full_stick_xy_mps).epsilon(0.01));
  }
}

TEST_CASE("a gust pushes a hovering drone while it lasts") {
  World w = hovering(0.3);
  double t = 0;
  w.gust(0, Vec3(0, 1.5, 0), 1.0, t);
  run(w, t, 1.0);
  const double vy_during = w.body(0).vel.y();
  CHECK(vy_during > 0.2);
  run(w, t, 4.0);  // rc 0 pulls the velocity back to zero after the gust
  CHECK(std::abs(w.body(0).vel.y()) < 0.02);
  CHECK(w.body(0).pos.y() > 0.2);
}

TEST_CASE("takeoff climbs to the takeoff altitude, land and emergency reach the ground") {
  Dynamics d;
  World w(1, d);
  double t = 0;
  REQUIRE(w.takeoff(0));
  CHECK_FALSE(w.takeoff(0));
  run(w, t, d.takeoff_spinup_s * 0.9);
  CHECK(w.body(0).pos.z() == 0.0);
  run(w, t, 3.0);
  CHECK(w.body(0).motor == Motor::flying);
  CHECK(w.body(0).pos.z() == Approx(d.takeoff_alt_m));
  REQUIRE(w.land(0));
  run(w, t, 3.0);
  CHECK(w.body(0).motor == Motor::landed);
  CHECK(w.body(0).pos.z() == 0.0);

  World e = hovering(0.0);
  double te = 0;
  e.emergency(0);
  CHECK(e.body(0).motor == Motor::falling);
  run(e, te, 0.2);
  CHECK(e.body(0).vel.z() < -1.5);  // free fall, ~g*t
  run(e, te, 1.0);
  CHECK(e.body(0).motor == Motor::landed);
  CHECK(e.body(0).pos.z() == 0.0);
}

TEST_CASE("landed drones ignore rc and flying drones stop at the floor") {
  World w(1, Dynamics{});
  double t = 0;
  w.set_rc(0, {100, 100, 100, 100}, t);
  run(w, t, 1.0);
  CHECK(w.body(0).pos.norm() == 0.0);
  World f = hovering(0.0);
  t = 0;
  f.set_rc(0, {0, 0, -100, 0}, t);
  run(f, t, 3.0);
  CHECK(f.body(0).pos.z() == 0.0);
  CHECK(f.body(0).vel.z() == 0.0);
}

TEST_CASE("a drone below another one sinks in its downwash") {
  World w(2, Dynamics{});
  for (std::size_t i = 0; i < 2; ++i) w.body(i).motor = Motor::flying;
  w.body(0).pos = Vec3(0, 0, 1.0);
  w.body(1).pos = Vec3(0.1, 0, 1.5);  // above, 0.1 m off
  double t = 0;
  run(w, t, 0.5);
  CHECK(w.body(0).pos.z() < 0.99);
  CHECK(w.body(1).pos.z() == Approx(1.5));
}

TEST_CASE("tilt follows the acceleration: nose down to speed up forward") {
  World w = hovering(1.0);
  double t = 0;
  w.set_rc(0, {0, 100, 0, 0}, t);
  run(w, t, 0.2);
  double pitch = 0, roll = 0;
  w.tilt(0, pitch, roll);
  CHECK(pitch < -0.05);
  CHECK(std::abs(roll) < 1e-6);
  // The body's thrust axis (z) leans forward in the world.
  const Vec3 up = w.orientation(0) * Vec3::UnitZ();
  CHECK(up.head<2>().dot(Eigen::Vector2d(std::cos(1.0), std::sin(1.0))) > 0.05);
}
