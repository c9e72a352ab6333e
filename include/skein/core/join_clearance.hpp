// A late join's clearance (issue 15, "Several daemons, one formation"): a follower daemon (B)
// joining a leader already flying (core::follow_start in_flight) takes off where its drones
// stand and flies them to their slots. Before it starts, their straight paths from where they
// are to their slots (leader frame: in it the leader sits at the origin however it flies) are
// checked against fixed points (the leader; any other drone the daemon knows of) and against
// each other, all flown together: drone k at p_k(s) = a_k + s (b_k - a_k), one progress
// s in [0, 1] for all (the form-up's paths share one duration and profile).
//  - path k to fixed point q: min over s of |p_k(s) - q| (the point's distance to the segment);
//  - paths j, k: min over s of |(a_k - a_j) + s ((b_k - a_k) - (b_j - a_j))| (the relative
//    position is linear in s).
// A least distance under the min separation is a conflict, named (which drones, how close).
// Wired into ControlStep::join_clear: a follower daemon that plans its own form-up (it never
// saw the leader daemon's form-up mark: a late join) checks each drone's way against fixed
// points, the leader and the leader daemon's followers from its share (each where it is and at
// its slot), with the starts taken when its fleet reaches `forming`: after the climb, in the
// leader frame of that tick (taken at B's takeoff, as first wired, they were not where B's
// form-up begins: A's leader flew on during the climb, and every late join was refused). On a
// conflict its drones hold where they are (leader frame) and the status alert names it. Its
// own drones are not checked against each other there (its form-up plan keeps them apart).
// The share carries the leader daemon's first kMaxDaemonDrones drones; when it says the daemon
// flies more (followers_total), the rest are unknown: no form-up, the drones hold (alert). Held,
// B takes no switch (FollowerSample::formup_held: A refuses one at once, naming B).
// Pure functions on plain values.
#pragma once

#include <cstddef>
#include <span>

#include "skein/core/geometry.hpp"

namespace skein::core {

/// The least distance found and, under the min separation, the pair that is closest.
struct JoinClearance {
  bool clear = true;
  double distance_m = 0;  // the least distance of any path to any point or other path
  int drone = -1;         // the joining drone (index into from/to) of the closest pair
  int other = -1;         // another joining drone (-1: a fixed point)
  int point = -1;         // a fixed point (-1: another joining drone)
};

/// The least distance of the segment a -> b to q. Control-loop safe.
double segment_point_distance(const Vec3& a, const Vec3& b, const Vec3& q) noexcept;
/// The least distance of two paths flown together: a0 -> b0 and a1 -> b1 at one progress s in
/// [0, 1]. Control-loop safe.
double paths_distance(const Vec3& a0, const Vec3& b0, const Vec3& a1, const Vec3& b1) noexcept;

/// The joining drones' straight paths from[k] -> to[k] (leader frame, m; from and to of one
/// size) against the fixed points and each other (see above). clear: every least distance
/// >= min_separation_m; else the closest pair (the first of equal ones: drones in order, fixed
/// points before other drones). With nothing to compare, clear with distance_m +inf. A
/// non-finite value is a conflict (distance NaN, drone named). Control-loop safe.
JoinClearance check_join(std::span<const Vec3> from, std::span<const Vec3> to,
                         std::span<const Vec3> fixed, double min_separation_m) noexcept;

}  // namespace skein::core
