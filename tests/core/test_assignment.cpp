// Tests of core/assignment: the Hungarian algorithm against brute force.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <set>

#include "skein/core/assignment.hpp"

using namespace skein::core;

namespace {
double brute_force(const Eigen::MatrixXd& c) {
  std::vector<int> cols(static_cast<std::size_t>(c.cols()));
  std::iota(cols.begin(), cols.end(), 0);
  double best = std::numeric_limits<double>::infinity();
  // Every injective map rows -> cols: permutations of the columns, first rows() entries.
  do {
    double s = 0;
    for (int i = 0; i < c.rows(); ++i) s += c(i, cols[i]);
    best = std::min(best, s);
  } while (std::next_permutation(cols.begin(), cols.end()));
  return best;
}
void check_valid(const Assignment& a, const Eigen::MatrixXd& c) {
  REQUIRE(a.ok());
  REQUIRE(a.slot_of.size() == static_cast<std::size_t>(c.rows()));
  std::set<int> used(a.slot_of.begin(), a.slot_of.end());
  CHECK(used.size() == a.slot_of.size());
  double s = 0;
  for (int i = 0; i < c.rows(); ++i) {
    REQUIRE(a.slot_of[i] >= 0);
    REQUIRE(a.slot_of[i] < c.cols());
    s += c(i, a.slot_of[i]);
  }
  CHECK(s == Approx(a.total_cost));
}
}  // namespace

TEST_CASE("Hungarian assignment equals brute force for random n = 1..7", "[assignment]") {
  std::mt19937 rng(20);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int n = 1; n <= 7; ++n) {
    for (int seed = 0; seed < 60; ++seed) {
      std::vector<Vec3> from, to;
      for (int i = 0; i < n; ++i) {
        from.emplace_back(u(rng), u(rng), 0.2 * u(rng));
        to.emplace_back(u(rng), u(rng), 0.0);
      }
      const Eigen::MatrixXd c = squared_distance_costs(from, to);
      const Assignment a = assign(c);
      check_valid(a, c);
      CHECK(a.total_cost == Approx(brute_force(c)).epsilon(1e-12));
    }
  }
}

TEST_CASE("Hungarian handles ties, integer costs and rectangular matrices", "[assignment]") {
  std::mt19937 rng(21);
  std::uniform_int_distribution<int> small(0, 3);
  for (int n = 1; n <= 6; ++n) {
    for (int extra = 0; extra <= 2; ++extra) {
      for (int seed = 0; seed < 30; ++seed) {
        Eigen::MatrixXd c(n, n + extra);
        for (int i = 0; i < c.rows(); ++i)
          for (int j = 0; j < c.cols(); ++j) c(i, j) = small(rng);  // many ties
        const Assignment a = assign(c);
        check_valid(a, c);
        CHECK(a.total_cost == brute_force(c));
      }
    }
  }
  const Eigen::MatrixXd same = Eigen::MatrixXd::Constant(5, 5, 2.0);
  const Assignment a = assign(same);
  check_valid(a, same);
  CHECK(a.total_cost == 10.0);
}

TEST_CASE("Hungarian: 1x1, empty, and bad input", "[assignment]") {
  Eigen::MatrixXd one(1, 1);
  one(0, 0) = 4.5;
  const Assignment a = assign(one);
  REQUIRE(a.ok());
  CHECK(a.slot_of == std::vector<int>{0});
  CHECK(a.total_cost == 4.5);

  const Assignment e = assign(Eigen::MatrixXd(0, 0));
  CHECK(e.ok());
  CHECK(e.slot_of.empty());

  const Assignment wide = assign(Eigen::MatrixXd::Zero(3, 2));
  CHECK_FALSE(wide.ok());
  CHECK(wide.error.find("3 followers but only 2 slots") != std::string::npos);

  Eigen::MatrixXd nan = Eigen::MatrixXd::Zero(2, 2);
  nan(1, 0) = std::nan("");
  CHECK_FALSE(assign(nan).ok());
  nan(1, 0) = INFINITY;
  CHECK(assign(nan).error.find("non-finite") != std::string::npos);
}

TEST_CASE("assign_slots keeps followers near their slots", "[assignment]") {
  Formation f{"f", {}};
  for (double y : {1.0, 0.0, -1.0}) {
    Slot s;
    s.lx = -1.0;
    s.ly = y;
    f.slots.push_back(s);
  }
  // Followers sitting close to slots 1, 0, 2 (in that order).
  const std::vector<Vec3> current{Vec3(-1.1, 0.1, 0), Vec3(-0.9, 1.1, 0), Vec3(-1.0, -0.8, 0)};
  const Assignment a = assign_slots(current, f);
  REQUIRE(a.ok());
  CHECK(a.slot_of == std::vector<int>{1, 0, 2});
}
