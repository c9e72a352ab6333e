// Slot assignment on a formation switch: the Hungarian algorithm (exact, O(n^2 m)) on squared
// distances, as Crazyswarm does. Pure; allocates: NOT control-loop safe (run it on a switch
// request, outside the loop).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "skein/core/formation.hpp"
#include "skein/core/geometry.hpp"

namespace skein::core {

struct Assignment {
  std::vector<int> slot_of;  // slot_of[row] = the column (slot) given to row (follower)
  double total_cost = 0.0;
  std::string error;  // empty when ok
  bool ok() const noexcept { return error.empty(); }
};

/// Minimum-cost assignment of every row to a distinct column: rows <= cols required (extra
/// columns stay free). An empty matrix gives an empty assignment. Non-finite costs, or more
/// rows than columns, give an error. Not control-loop safe.
Assignment assign(const Eigen::MatrixXd& cost);

/// cost(i, j) = |from[i] - to[j]|^2. Not control-loop safe.
Eigen::MatrixXd squared_distance_costs(const std::vector<Vec3>& from, const std::vector<Vec3>& to);

/// A slot as a leader-frame point (lx, ly, dz).
inline Vec3 slot_point(const Slot& s) noexcept {
  return Vec3(s.lx, s.ly, s.dz);
}

/// Assigns followers at leader-frame positions `current` (x, y, dz) to the slots of
/// `target`, minimising the sum of squared distances. Not control-loop safe.
Assignment assign_slots(const std::vector<Vec3>& current, const Formation& target);

}  // namespace skein::core
