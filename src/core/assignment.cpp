#include "skein/core/assignment.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace skein::core {

Assignment assign(const Eigen::MatrixXd& cost) {
  Assignment out;
  const int n = static_cast<int>(cost.rows());
  const int m = static_cast<int>(cost.cols());
  if (n == 0) return out;
  if (n > m) {
    out.error =
        "assignment: " + std::to_string(n) + " followers but only " + std::to_string(m) + " slots";
    return out;
  }
  if (!cost.allFinite()) {
    out.error = "assignment: the cost matrix has a non-finite entry";
    return out;
  }
  // Shortest augmenting paths with potentials (Kuhn-Munkres, O(n^2 m)); 1-based with a
  // virtual column 0. u: row potentials, v: column potentials, p[j]: row matched to column j.
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> u(n + 1, 0.0), v(m + 1, 0.0), minv(m + 1);
  std::vector<int> p(m + 1, 0), way(m + 1, 0);
  std::vector<bool> used(m + 1);
  for (int i = 1; i <= n; ++i) {
    p[0] = i;
    int j0 = 0;
    std::fill(minv.begin(), minv.end(), inf);
    std::fill(used.begin(), used.end(), false);
    do {
      used[j0] = true;
      const int i0 = p[j0];
      double delta = inf;
      int j1 = 0;
      for (int j = 1; j <= m; ++j) {
        if (used[j]) continue;
        const double cur = cost(i0 - 1, j - 1) - u[i0] - v[j];
        if (cur < minv[j]) {
          minv[j] = cur;
          way[j] = j0;
        }
        if (minv[j] < delta) {
          delta = minv[j];
          j1 = j;
        }
      }
      for (int j = 0; j <= m; ++j) {
        if (used[j]) {
          u[p[j]] += delta;
          v[j] -= delta;
        } else {
          minv[j] -= delta;
        }
      }
      j0 = j1;
    } while (p[j0] != 0);
    do {
      const int j1 = way[j0];
      p[j0] = p[j1];
      j0 = j1;
    } while (j0 != 0);
  }
  out.slot_of.assign(n, -1);
  for (int j = 1; j <= m; ++j) {
    if (p[j] != 0) out.slot_of[p[j] - 1] = j - 1;
  }
  for (int i = 0; i < n; ++i) out.total_cost += cost(i, out.slot_of[i]);
  return out;
}

Eigen::MatrixXd squared_distance_costs(const std::vector<Vec3>& from, const std::vector<Vec3>& to) {
  Eigen::MatrixXd c(static_cast<Eigen::Index>(from.size()), static_cast<Eigen::Index>(to.size()));
  for (std::size_t i = 0; i < from.size(); ++i) {
    for (std::size_t j = 0; j < to.size(); ++j) {
      c(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) =
          (from[i] - to[j]).squaredNorm();
    }
  }
  return c;
}

Assignment assign_slots(const std::vector<Vec3>& current, const Formation& target) {
  std::vector<Vec3> to;
  to.reserve(target.slots.size());
  for (const Slot& s : target.slots) to.push_back(slot_point(s));
  return assign(squared_distance_costs(current, to));
}

}  // namespace skein::core
