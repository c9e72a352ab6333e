// Formation-switch planning: every follower moves from its start slot to its end slot (leader
// frame) along a minimum-jerk path
//   slot(t) = start + (end - start) s(tau),  s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5,
//   tau = clamp((t - delay) / duration, 0, 1)
// (zero velocity and acceleration at both ends), plus an optional altitude bump: dz rises by
// `bump` over the first `bump_ramp` of the path (shaped by s), holds, and descends over the last
// `bump_ramp` (also zero velocity at the ends).
//
// plan_transition() makes the switch safe by prioritised planning: followers are planned one
// after another; each takes the cheapest (delay, bump) that keeps it at least min_separation
// from the leader (at the leader-frame origin) and from every follower already planned, checked
// by dense sampling over the whole switch with a margin for the motion between samples (so the
// true continuous-time minimum is at least min_separation - 1e-4 m). Several planning orders are
// tried. A plan that cannot be made safe is returned with feasible = false and an error.
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "skein/core/formation.hpp"
#include "skein/core/geometry.hpp"

namespace skein::core {

/// s(tau) and its first two derivatives (tau clamped to [0, 1]). Control-loop safe.
double min_jerk(double tau) noexcept;
double min_jerk_rate(double tau) noexcept;
double min_jerk_accel(double tau) noexcept;

struct SlotPath {
  Slot start;
  Slot end;
  double delay = 0.0;      // s before this follower starts moving
  double duration = 1.0;   // s of motion (> 0)
  double bump = 0.0;       // temporary extra dz in the middle of the path (m)
  double bump_ramp = 0.3;  // fraction of the path spent rising (and descending), (0, 0.5]
  double end_time() const noexcept { return delay + duration; }
};

struct TransitionOptions {
  double duration = 3.0;        // s each follower takes to move
  double min_separation = 0.5;  // m, centre to centre (3-D)
  double sample_dt = 0.01;      // s between separation checks
  double bump_step = 0.0;       // m per bump level; 0 means min_separation
  double max_bump = 1.0;        // m
  double max_delay = 0.0;       // s; 0 means 3 * duration
  double bump_ramp = 0.3;
  bool include_leader = true;  // also keep clear of the leader at the origin
};

struct TransitionPlan {
  std::vector<SlotPath> paths;  // paths[i]: follower i (the order of the start/end lists)
  double min_separation = 0.0;  // the sampled minimum over the plan (m); inf with < 2 bodies
  double total_duration = 0.0;  // s until the last follower arrives
  bool feasible = false;
  std::string error;  // why not feasible (or bad input)
};

/// Plans a switch (see the header comment). start.size() must equal end.size(); values finite;
/// options positive. Not control-loop safe (allocates; O(candidates * n^2 * T/dt)).
TransitionPlan plan_transition(const std::vector<Slot>& start, const std::vector<Slot>& end,
                               const TransitionOptions& options);

/// The minimum centre-to-centre distance over the plan, sampled every sample_dt (and at the end),
/// between followers and, if include_leader, between each follower and the leader at the origin.
/// Not meant for the control loop (O(T/dt * n^2)).
double min_separation_along(const TransitionPlan& plan, double sample_dt = 0.01,
                            bool include_leader = true);

/// One path at time t (t since the start of the switch). Control-loop safe.
Slot sample(const SlotPath& path, double t) noexcept;
/// The leader-frame velocity (d/dt of lx, ly, dz) of one path at t. Control-loop safe.
Vec3 sample_velocity(const SlotPath& path, double t) noexcept;

/// Every follower's slot at time t, written into out[0 .. min(out.size(), paths.size())).
/// Returns how many were written. Control-loop safe (no allocation).
std::size_t sample(const TransitionPlan& plan, double t, std::span<Slot> out) noexcept;

}  // namespace skein::core
