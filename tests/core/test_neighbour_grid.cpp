// NeighbourGrid: every point within one cell of another is among its candidates, each candidate
// once, left-out and non-finite points never; checked against every pair for random fleets.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "skein/core/neighbour_grid.hpp"

using skein::core::NeighbourGrid;
using skein::core::Vec3;

TEST_CASE("neighbour grid: candidates hold every point within a cell, once each") {
  std::mt19937 rng(7);
  for (const std::size_t n :
       {std::size_t{1}, std::size_t{7}, std::size_t{300}, std::size_t{1024}}) {
    for (const double spread : {3.0, 40.0}) {
      INFO(n << " points over " << spread << " m");
      std::uniform_real_distribution<double> u(-spread, spread);
      std::vector<Vec3> p(n);
      std::vector<bool> keep(n);
      for (std::size_t i = 0; i < n; ++i) {
        p[i] = Vec3(u(rng), u(rng), 0.5 * u(rng));
        keep[i] = i % 5 != 2;
      }
      if (n > 3) p[3] = Vec3(std::numeric_limits<double>::quiet_NaN(), 0, 1);
      const double cell = 0.5 + (n % 3) * 0.25;
      NeighbourGrid g(n);
      g.build(
          n, cell, [&](std::size_t i) -> const Vec3& { return p[i]; },
          [&](std::size_t i) { return static_cast<bool>(keep[i]); });
      std::size_t pairs = 0;
      for (std::size_t i = 0; i < n; ++i) {
        std::vector<int> seen(n, 0);
        g.near(p[i], [&](std::size_t j) { ++seen[j]; });
        for (std::size_t j = 0; j < n; ++j) {
          INFO("point " << i << " candidate " << j);
          REQUIRE(seen[j] <= 1);
          const bool filed = keep[j] && !(n > 3 && j == 3);
          if (!filed) REQUIRE(seen[j] == 0);
          if (filed && i != 3 && (p[i] - p[j]).norm() < cell) {
            REQUIRE(seen[j] == 1);
            ++pairs;
          }
        }
      }
      CHECK(pairs >= n - n / 5 - 1);  // each filed point finds itself at least
    }
  }
}
