// Tests of core/transition: minimum-jerk switch plans kept at the minimum separation.
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <random>

#include "skein/core/transition.hpp"

using namespace skein::core;

namespace {
Slot at(double lx, double ly, double dz = 0.0) {
  Slot s;
  s.lx = lx;
  s.ly = ly;
  s.dz = dz;
  return s;
}
Vec3 pt(const Slot& s) {
  return Vec3(s.lx, s.ly, s.dz);
}

// n random slots in a box behind/around the leader, each >= sep from the others and the leader.
std::vector<Slot> random_layout(std::mt19937& rng, int n, double sep) {
  std::uniform_real_distribution<double> x(-2.5, 1.0), y(-2.0, 2.0);
  std::vector<Slot> out;
  while (static_cast<int>(out.size()) < n) {
    const Slot s = at(x(rng), y(rng));
    bool ok = pt(s).norm() >= sep * 1.05;
    for (const Slot& o : out) ok = ok && (pt(o) - pt(s)).norm() >= sep * 1.05;
    if (ok) out.push_back(s);
  }
  return out;
}

// Independent check: sample with the control-loop API every dt, distances between everyone.
double independent_min(const TransitionPlan& plan, double dt) {
  std::array<Slot, 16> buf{};
  double best = std::numeric_limits<double>::infinity();
  for (double t = 0.0; t <= plan.total_duration + dt; t += dt) {
    const std::size_t n = sample(plan, t, buf);
    for (std::size_t i = 0; i < n; ++i) {
      best = std::min(best, pt(buf[i]).norm());
      for (std::size_t j = i + 1; j < n; ++j)
        best = std::min(best, (pt(buf[i]) - pt(buf[j])).norm());
    }
  }
  return best;
}
}  // namespace

TEST_CASE("min_jerk: endpoints, symmetry, zero rate and acceleration at the ends", "[transition]") {
  CHECK(min_jerk(0.0) == 0.0);
  CHECK(min_jerk(1.0) == 1.0);
  CHECK(min_jerk(0.5) == Approx(0.5));
  CHECK(min_jerk(-1.0) == 0.0);
  CHECK(min_jerk(2.0) == 1.0);
  CHECK(min_jerk_rate(0.0) == 0.0);
  CHECK(min_jerk_rate(1.0) == 0.0);
  CHECK(min_jerk_accel(0.0) == 0.0);
  CHECK(min_jerk_accel(1.0) == 0.0);
  for (double t = 0.01; t < 1.0; t += 0.01) {
    CHECK(min_jerk(t) + min_jerk(1 - t) == Approx(1.0));
    const double h = 1e-6;
    CHECK(min_jerk_rate(t) == Approx((min_jerk(t + h) - min_jerk(t - h)) / (2 * h)).margin(1e-6));
    CHECK(min_jerk_accel(t) ==
          Approx((min_jerk_rate(t + h) - min_jerk_rate(t - h)) / (2 * h)).margin(1e-5));
  }
}

TEST_CASE("random switches never come closer than the limit", "[transition]") {
  std::mt19937 rng(30);
  const double sep = 0.5;
  TransitionOptions o;
  o.min_separation = sep;
  o.duration = 3.0;
  int staggered = 0;
  for (int n = 2; n <= 7; ++n) {
    for (int k = 0; k < 8; ++k) {
      const std::vector<Slot> a = random_layout(rng, n, sep);
      std::vector<Slot> b = random_layout(rng, n, sep);
      std::shuffle(b.begin(), b.end(), rng);  // not the optimal assignment: paths cross
      const TransitionPlan plan = plan_transition(a, b, o);
      INFO("n " << n << " k " << k << " error " << plan.error);
      REQUIRE(plan.feasible);
      REQUIRE(plan.paths.size() == static_cast<std::size_t>(n));
      CHECK(plan.min_separation >= sep);
      CHECK(min_separation_along(plan, 0.001) >= sep - 1e-4);
      CHECK(independent_min(plan, 0.002) >= sep - 1e-4);
      double end = 0;
      for (const SlotPath& p : plan.paths) {
        end = std::max(end, p.end_time());
        if (p.delay > 0 || p.bump != 0) ++staggered;
      }
      CHECK(plan.total_duration == Approx(end));
      // Endpoints exact.
      std::array<Slot, 8> s{};
      REQUIRE(sample(plan, 0.0, s) == static_cast<std::size_t>(n));
      for (int i = 0; i < n; ++i) CHECK((pt(s[i]) - pt(a[i])).norm() == 0.0);
      sample(plan, plan.total_duration, s);
      for (int i = 0; i < n; ++i) CHECK((pt(s[i]) - pt(b[i])).norm() < 1e-15);
    }
  }
  CHECK(staggered > 0);  // crossing random paths needed staggering somewhere
}

TEST_CASE("swapping two followers forces a stagger", "[transition]") {
  const std::vector<Slot> a{at(-1.0, 0.5), at(-1.0, -0.5)};
  const std::vector<Slot> b{a[1], a[0]};
  TransitionOptions o;
  o.min_separation = 0.5;
  // Unstaggered, they would meet in the middle.
  TransitionPlan naive;
  for (int i = 0; i < 2; ++i) {
    SlotPath p;
    p.start = a[i];
    p.end = b[i];
    p.duration = o.duration;
    naive.paths.push_back(p);
  }
  CHECK(min_separation_along(naive, 0.01) < 0.01);
  const TransitionPlan plan = plan_transition(a, b, o);
  REQUIRE(plan.feasible);
  CHECK((plan.paths[0].bump != 0.0 || plan.paths[1].bump != 0.0 || plan.paths[0].delay > 0 ||
         plan.paths[1].delay > 0));
  CHECK(independent_min(plan, 0.001) >= 0.5 - 1e-4);
}

TEST_CASE("a path through the leader gets an altitude bump", "[transition]") {
  const std::vector<Slot> a{at(1.0, 0.0)};
  const std::vector<Slot> b{at(-1.0, 0.0)};
  TransitionOptions o;
  o.min_separation = 0.5;
  const TransitionPlan plan = plan_transition(a, b, o);
  REQUIRE(plan.feasible);
  CHECK(plan.paths[0].bump > 0.0);
  CHECK(independent_min(plan, 0.001) >= 0.5 - 1e-4);
  // The bump is temporary: back at the end altitude when done.
  CHECK(sample(plan.paths[0], plan.total_duration).dz == 0.0);
  CHECK(sample(plan.paths[0], plan.paths[0].delay + 0.5 * plan.paths[0].duration).dz ==
        Approx(plan.paths[0].bump));
  // Without the leader check no bump is needed.
  o.include_leader = false;
  const TransitionPlan free = plan_transition(a, b, o);
  REQUIRE(free.feasible);
  CHECK(free.paths[0].bump == 0.0);
  CHECK(free.paths[0].delay == 0.0);
}

TEST_CASE("paths start and end at rest and velocity is the derivative of position",
          "[transition]") {
  SlotPath p;
  p.start = at(-1.0, 1.0, 0.0);
  p.end = at(-2.0, -0.5, 0.3);
  p.start.dyaw = 3.0;
  p.end.dyaw = -3.0;  // shortest way: through pi, not through 0
  p.delay = 0.5;
  p.duration = 2.0;
  p.bump = 0.5;
  CHECK(sample_velocity(p, p.delay).norm() == 0.0);
  CHECK(sample_velocity(p, p.end_time()).norm() == 0.0);
  const double h = 1e-6;
  CHECK(sample_velocity(p, p.delay + 1e-3).norm() < 1e-4);
  CHECK(sample_velocity(p, p.end_time() - 1e-3).norm() < 1e-4);
  for (double t = 0.0; t <= 3.0; t += 0.01) {
    const Vec3 fd = (pt(sample(p, t + h)) - pt(sample(p, t - h))) / (2 * h);
    CHECK((fd - sample_velocity(p, t)).norm() < 1e-5);
    CHECK(std::abs(sample(p, t).dyaw) >= 3.0 - 1e-12);  // never swings through 0
  }
  CHECK(pt(sample(p, 0.0)) == pt(p.start));
  CHECK(pt(sample(p, 10.0)) == pt(p.end));
  CHECK(sample(p, 10.0).dyaw == -3.0);
  CHECK(pt(sample(p, std::nan(""))) == pt(p.start));
}

TEST_CASE("followers exactly at the limit may move in parallel or tangentially", "[transition]") {
  // A column at exactly the minimum separation shifts sideways as a whole: the distance between
  // the two never changes, so no stagger is needed.
  const std::vector<Slot> a{at(-0.5, 0.0), at(-1.0, 0.0)};
  const std::vector<Slot> b{at(-0.5, 1.0), at(-1.0, 1.0)};
  TransitionOptions o;
  o.min_separation = 0.5;
  // (slot 1 also starts exactly at the limit from the leader and moves tangentially)
  const TransitionPlan plan = plan_transition(a, b, o);
  REQUIRE(plan.feasible);
  for (const SlotPath& p : plan.paths) {
    CHECK(p.delay == 0.0);
    CHECK(p.bump == 0.0);
  }
  CHECK(plan.min_separation == Approx(0.5));
  CHECK(plan.total_duration == Approx(o.duration));
}

TEST_CASE("plan_transition rejects bad input with a reason", "[transition]") {
  TransitionOptions o;
  const std::vector<Slot> two{at(-1, 1), at(-1, -1)};
  const std::vector<Slot> one{at(-1, 1)};
  const TransitionPlan p = plan_transition(two, one, o);
  CHECK_FALSE(p.feasible);
  CHECK(p.error.find("2 start slots but 1 end slots") != std::string::npos);
  std::vector<Slot> bad = two;
  bad[1].dz = std::nan("");
  CHECK(plan_transition(two, bad, o).error.find("follower 2") != std::string::npos);
  o.duration = 0.0;
  CHECK_FALSE(plan_transition(two, two, o).error.empty());
  o.duration = 3.0;
  o.bump_ramp = 0.7;
  CHECK_FALSE(plan_transition(two, two, o).error.empty());
  // Starting too close can never be made safe.
  TransitionOptions ok;
  const TransitionPlan close =
      plan_transition({at(-1, 0), at(-1, 0.2)}, {at(-1, 0), at(-1, 0.2)}, ok);
  CHECK_FALSE(close.feasible);
  CHECK(close.error.find("no conflict-free") != std::string::npos);
  // An empty switch is trivially fine; a short output span is respected.
  CHECK(plan_transition({}, {}, ok).feasible);
  const TransitionPlan fine = plan_transition(two, two, ok);
  REQUIRE(fine.feasible);
  std::array<Slot, 1> small{};
  CHECK(sample(fine, 1.0, small) == 1);
}
