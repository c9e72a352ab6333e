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
};

/// Hungarian assignment (core/assignment.hpp) of the active followers to the target slots on
/// squared leader-frame distances, then a planned transition (core/transition.hpp), its one
/// duration the longest of duration_s and 1.875 D / max_speed_mps over the paths (a minimum-jerk
/// path of length D over T peaks at 1.875 D / T). Never throws: a failure is a result with
/// feasible = false and the reason.
/// Not control-loop safe (allocates).
PlanResult plan_switch(const PlanRequest& req) noexcept;

}  // namespace skein::core
