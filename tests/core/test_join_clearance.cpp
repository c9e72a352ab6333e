// A late join's clearance (core/join_clearance.hpp): straight paths to the slots against fixed
// points and each other, to the equation and against a dense sampling.
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include "skein/core/join_clearance.hpp"

using skein::core::check_join;
using skein::core::paths_distance;
using skein::core::segment_point_distance;
using skein::core::Vec3;

namespace {

// min over s of the distance, sampled every 1/4000 of the way.
double sampled_paths(const Vec3& a0, const Vec3& b0, const Vec3& a1, const Vec3& b1) {
  double m = std::numeric_limits<double>::infinity();
  for (int i = 0; i <= 4000; ++i) {
    const double s = i / 4000.0;
    m = std::min(m, ((a0 + s * (b0 - a0)) - (a1 + s * (b1 - a1))).norm());
  }
  return m;
}

}  // namespace

TEST_CASE("join clearance: segment-point and path-path distances match a dense sampling") {
  // A sweep of starts, ends and points on a grid (deterministic, 3^9 combinations thinned).
  const double v[] = {-1.5, 0.0, 1.2};
  int n = 0;
  for (double ax : v)
    for (double ay : v)
      for (double bx : v)
        for (double by : v)
          for (double qx : v)
            for (double qy : v)
              for (double dz : {0.0, 0.4}) {
                const Vec3 a(ax, ay, 0), b(bx, by, dz), q(qx, qy, 0.2);
                const Vec3 a1(qx, ay, dz), b1(bx, qy, 0);
                CAPTURE(ax, ay, bx, by, qx, qy, dz);
                const double sp = sampled_paths(a, b, q, q);  // a point: a path that stays
                CHECK(segment_point_distance(a, b, q) == Approx(sp).margin(1e-3));
                CHECK(segment_point_distance(a, b, q) <= sp + 1e-12);
                const double pp = sampled_paths(a, b, a1, b1);
                CHECK(paths_distance(a, b, a1, b1) == Approx(pp).margin(1e-3));
                CHECK(paths_distance(a, b, a1, b1) <= pp + 1e-12);
                ++n;
              }
  CHECK(n == 1458);
}

TEST_CASE("join clearance: a path through the leader is a conflict naming the drone and point") {
  const std::array<Vec3, 2> from = {Vec3(1.0, 0.05, 0), Vec3(0, 3, 0)};
  const std::array<Vec3, 2> to = {Vec3(-1.0, 0.05, 0), Vec3(-0.9, 3, 0)};
  const std::array<Vec3, 1> leader = {Vec3::Zero()};
  const auto c = check_join(from, to, leader, 0.5);
  CHECK_FALSE(c.clear);
  CHECK(c.drone == 0);
  CHECK(c.point == 0);
  CHECK(c.other == -1);
  CHECK(c.distance_m == Approx(0.05));
  // Around it, no conflict; the least distance is still said.
  const std::array<Vec3, 2> around_to = {Vec3(1.0, 1.5, 0), Vec3(-0.9, 3, 0)};
  const auto ok = check_join(from, around_to, leader, 0.5);
  CHECK(ok.clear);
  CHECK(ok.drone == -1);
  CHECK(ok.distance_m >= 0.5);
}

TEST_CASE("join clearance: crossing paths conflict only when the drones meet at one time") {
  const std::array<Vec3, 1> none = {Vec3(100, 100, 0)};
  // An X flown together: both at the centre at s = 0.5.
  const std::array<Vec3, 2> from = {Vec3(-1, -1, 0), Vec3(-1, 1, 0)};
  const std::array<Vec3, 2> to = {Vec3(1, 1, 0), Vec3(1, -1, 0)};
  const auto x = check_join(from, to, none, 0.5);
  CHECK_FALSE(x.clear);
  CHECK(x.drone == 0);
  CHECK(x.other == 1);
  CHECK(x.point == -1);
  CHECK(x.distance_m == Approx(0.0).margin(1e-12));
  // The same lines, one drone starting at the far end: they pass the centre at other times.
  const std::array<Vec3, 2> late_from = {Vec3(-1, -1, 0), Vec3(1, -1, 0)};
  const std::array<Vec3, 2> late_to = {Vec3(1, 1, 0), Vec3(-1, 1, 0)};
  // Drone 1 now flies (1,-1) -> (-1,1): at s the two are (2s-1, 2s-1) and (1-2s, 2s-1).
  const auto y = check_join(late_from, late_to, none, 0.5);
  CHECK_FALSE(y.clear);  // they still meet at s = 0.5: (0, 0) both
  const std::array<Vec3, 2> apart_from = {Vec3(-1, -1, 0), Vec3(1, 1.5, 0)};
  const std::array<Vec3, 2> apart_to = {Vec3(1, 1, 0), Vec3(3, 3.5, 0)};
  const auto z = check_join(apart_from, apart_to, none, 0.5);
  CHECK(z.clear);  // parallel, 2.5 apart in x/y at every s
  CHECK(z.distance_m == Approx(std::hypot(2.0, 2.5)));
}

TEST_CASE("join clearance: a sweep over the separation threshold and unknown values") {
  const std::array<Vec3, 2> from = {Vec3(0, 2, 0), Vec3(0, -2, 0)};
  const std::array<Vec3, 2> to = {Vec3(0, 0.6, 0), Vec3(0, -0.8, 0)};
  const std::array<Vec3, 1> leader = {Vec3::Zero()};
  for (const double sep : {0.3, 0.59, 0.61, 0.79, 0.81, 1.5}) {
    CAPTURE(sep);
    const auto c = check_join(from, to, leader, sep);
    CHECK(c.distance_m == Approx(0.6));  // drone 0's end, 0.6 from the leader
    CHECK(c.clear == (sep <= 0.6));
    if (!c.clear) {
      CHECK(c.drone == 0);
      CHECK(c.point == 0);
    }
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int bad = 0; bad < 3; ++bad) {
    CAPTURE(bad);
    auto f = from;
    auto t = to;
    auto l = leader;
    if (bad == 0) f[1].x() = nan;
    if (bad == 1) t[1].z() = nan;
    if (bad == 2) l[0].y() = nan;
    const auto c = check_join(f, t, l, 0.5);
    CHECK_FALSE(c.clear);
    CHECK(std::isnan(c.distance_m));
    CHECK(c.drone == (bad == 2 ? 0 : 1));
  }
  const auto empty = check_join({}, {}, leader, 0.5);
  CHECK(empty.clear);
  CHECK(std::isinf(empty.distance_m));
}
