// Planning a formation switch (or a form-up): the Hungarian assignment of the active followers
// to the target slots (core/assignment.hpp), then a planned minimum-jerk transition
// (core/transition.hpp), lengthened so that no path peaks above a speed limit.
//
// The records are fixed size and trivially copyable so that they cross the control loop's SPSC
// rings (daemon/planner.hpp) without allocating; plan_switch() itself allocates and runs on the
// planner's thread, never in the loop.
#pragma once

#include <cstddef>
#include <cstdint>

#include "skein/core/formation.hpp"
#include "skein/core/limits.hpp"
#include "skein/core/transition.hpp"

namespace skein::core {

/// Fixed points a plan is checked against (not planned around): another daemon's followers.
inline constexpr std::size_t kMaxFixedPoints = 64;

/// Everything the planner needs, copied out of the loop (trivially copyable).
struct PlanRequest {
  std::uint64_t op_id = 0;
  int formation = -1;                  // target formation index
  std::size_t n = 0;                   // active followers
  int drone[kMaxDrones] = {};          // their drone indices
  Slot start[kMaxDrones] = {};         // their current (commanded) slots
  double current[kMaxDrones][3] = {};  // their measured leader-frame positions (lx, ly, dz)
  std::size_t m = 0;                   // target slots
  Slot target[kMaxDrones] = {};
  double duration_s = 3.0;   // the shortest switch
  double max_speed_mps = 0;  // > 0: lengthen it so no path peaks above this (leader frame)
  double min_separation_m = 0.5;
  bool assign = true;  // false: follower k goes to target[k] (the config's initial mapping)
  // Form-up across daemons: the follower daemons' followers as fixed leader-frame points (each
  // one's reported position and its commanded slot); the plan is checked against them, not
  // planned around them (fixed_clearance below).
  std::size_t n_fixed = 0;
  double fixed[kMaxFixedPoints][3] = {};
};

/// The planned switch (trivially copyable).
struct PlanResult {
  std::uint64_t op_id = 0;
  int formation = -1;
  bool feasible = false;
  char reason[160] = {};
  std::size_t n = 0;
  int drone[kMaxDrones] = {};
  SlotPath path[kMaxDrones] = {};
  double total_duration_s = 0;
  double min_separation_m = 0;
  // With fixed points: the least distance of any path to any of them, and the closest pair
  // when that is under the request's min separation (-1: no conflict).
  double fixed_clearance_m = 0;
  int conflict_path = -1;
  int conflict_point = -1;
};

/// The least 3-D distance between the paths p.path[0 .. p.n) (leader frame, sampled every dt
/// over p.total_duration_s and at its end) and the points pts[0 .. m); *path / *point: the
/// closest pair (-1 with no paths or points: +inf). Control-loop safe (no allocation;
/// O(T/dt * n * m)).
double fixed_clearance(const PlanResult& p, const double (*pts)[3], std::size_t m, double dt,
                       int* path, int* point) noexcept;

/// Hungarian assignment (core/assignment.hpp) of the active followers to the target slots on
/// squared leader-frame distances, then a planned transition (core/transition.hpp), its one
/// duration the longest of duration_s and 1.875 D / max_speed_mps over the paths (a minimum-jerk
/// path of length D over T peaks at 1.875 D / T). Never throws: a failure is a result with
/// feasible = false and the reason.
/// With fixed points (n_fixed > 0) the result carries fixed_clearance_m and, when under
/// min_separation_m, the conflicting path and point (the plan is still feasible: a check).
/// Not control-loop safe (allocates).
PlanResult plan_switch(const PlanRequest& req) noexcept;

}  // namespace skein::core
