// Tests of core/leader_follower: eq. 1-6, pinned by central finite differences.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "skein/core/leader_follower.hpp"

using namespace skein::core;

namespace {
PlanarState random_state(std::mt19937& rng) {
  std::uniform_real_distribution<double> pos(-4.0, 4.0), ang(-M_PI, M_PI), vel(-1.5, 1.5),
      rate(-1.5, 1.5);
  PlanarState s;
  s.x = pos(rng);
  s.y = pos(rng);
  s.psi = ang(rng);
  s.vx = vel(rng);
  s.vy = vel(rng);
  s.omega = rate(rng);
  return s;
}
}  // namespace

TEST_CASE("eq. 1: advance() is the exact integral of kinematics()", "[leader_follower]") {
  std::mt19937 rng(10);
  const double h = 1e-5;
  for (int i = 0; i < 200; ++i) {
    const PlanarState s = random_state(rng);
    const PlanarRates r = kinematics(s);
    const PlanarState a = advance(s, h), b = advance(s, -h);
    CHECK((a.x - b.x) / (2 * h) == Approx(r.x_dot).margin(1e-7));
    CHECK((a.y - b.y) / (2 * h) == Approx(r.y_dot).margin(1e-7));
    CHECK((a.psi - b.psi) / (2 * h) == Approx(r.psi_dot).margin(1e-9));
    // Constant body velocity and yaw rate: the speed is preserved along the arc, and a full
    // step equals many small steps.
    PlanarState many = s;
    for (int k = 0; k < 100; ++k) many = advance(many, 0.01);
    const PlanarState one = advance(s, 1.0);
    CHECK(many.x == Approx(one.x).margin(1e-9));
    CHECK(many.y == Approx(one.y).margin(1e-9));
  }
  PlanarState fwd;
  fwd.psi = M_PI / 2;
  fwd.vx = 1.0;
  const PlanarRates r = kinematics(fwd);  // facing +y, moving forward -> world +y
  CHECK(r.x_dot == Approx(0.0).margin(1e-12));
  CHECK(r.y_dot == Approx(1.0));
}

TEST_CASE("eq. 2: the follower's position in the leader frame", "[leader_follower]") {
  PlanarState L, F;
  L.psi = M_PI / 2;  // leader faces world +y
  F.x = 1.0;         // follower at world +x: on the leader's right
  const Vec2 l = separation(L, F);
  CHECK(l.x() == Approx(0.0).margin(1e-12));
  CHECK(l.y() == Approx(-1.0));
  L.psi = 0.0;
  L.x = 2.0;  // follower 1 m behind a leader facing +x
  const Vec2 l2 = separation(L, F);
  CHECK(l2.x() == Approx(-1.0));
  CHECK(l2.y() == Approx(0.0).margin(1e-12));
}

TEST_CASE("eq. 3: polar and cartesian forms round trip", "[leader_follower]") {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int i = 0; i < 200; ++i) {
    const Vec2 l(u(rng), u(rng));
    const Polar p = to_polar(l);
    CHECK(p.l == Approx(l.norm()));
    CHECK((from_polar(p) - l).norm() < 1e-12);
  }
  const Polar p = to_polar(Vec2(0.0, 2.0));
  CHECK(p.psi == Approx(M_PI / 2));
}

TEST_CASE("eq. 4 matches the finite difference of eq. 2 along eq. 1", "[leader_follower]") {
  std::mt19937 rng(12);
  const double h = 1e-5;
  for (int i = 0; i < 300; ++i) {
    const PlanarState L = random_state(rng), F = random_state(rng);
    const Vec2 fd =
        (separation(advance(L, h), advance(F, h)) - separation(advance(L, -h), advance(F, -h))) /
        (2 * h);
    const Vec2 rate = separation_rate(L, F);
    CHECK(rate.x() == Approx(fd.x()).margin(1e-6));
    CHECK(rate.y() == Approx(fd.y()).margin(1e-6));
  }
}

TEST_CASE("eq. 6 matches the finite difference of eq. 5 along eq. 1", "[leader_follower]") {
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  const double h = 1e-5;
  for (int i = 0; i < 300; ++i) {
    const PlanarState L = random_state(rng), F = random_state(rng);
    const Vec2 ld(u(rng), u(rng));
    auto err = [&](double t) {
      return formation_error(ld, separation(advance(L, t), advance(F, t)));
    };
    auto epsi = [&](double t) { return advance(F, t).psi - advance(L, t).psi; };
    const Vec2 fd = (err(h) - err(-h)) / (2 * h);
    const ErrorRates r = formation_error_rate(ld, L, F);
    CHECK(r.ex_dot == Approx(fd.x()).margin(1e-6));
    CHECK(r.ey_dot == Approx(fd.y()).margin(1e-6));
    CHECK(r.epsi_dot == Approx((epsi(h) - epsi(-h)) / (2 * h)).margin(1e-8));
    // eq. 5 is l^d - l, so eq. 6's planar part is minus eq. 4.
    const Vec2 l_dot = separation_rate(L, F);
    CHECK(r.ex_dot == Approx(-l_dot.x()).margin(1e-12));
    CHECK(r.ey_dot == Approx(-l_dot.y()).margin(1e-12));
  }
}

TEST_CASE("eq. 5: zero error at the desired separation", "[leader_follower]") {
  PlanarState L, F;
  L.x = 1.0;
  L.y = 2.0;
  L.psi = 0.6;
  const Vec2 ld(-1.0, 0.5);
  const Vec2 w(std::cos(L.psi) * ld.x() - std::sin(L.psi) * ld.y(),
               std::sin(L.psi) * ld.x() + std::cos(L.psi) * ld.y());
  F.x = L.x + w.x();
  F.y = L.y + w.y();
  CHECK(formation_error(ld, separation(L, F)).norm() < 1e-12);
  F.x += 0.1;
  CHECK(formation_error(ld, separation(L, F)).norm() == Approx(0.1));
}
