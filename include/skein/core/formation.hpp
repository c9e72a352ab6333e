// Formations: named sets of follower slots in the leader frame (the l^d of eq. 3 and 5).
// Pure value types; validation and the generators are pure functions that allocate (NOT
// control-loop safe: call them when loading or switching, outside the loop).
#pragma once

#include <string>
#include <vector>

namespace skein::core {

/// One follower slot, in the leader's body frame (x forward, y left), metres; eq. 3:
/// l^d_x = l cos(psi), l^d_y = l sin(psi). dz is an altitude offset from the leader's altitude,
/// dyaw a yaw offset from the leader's yaw (rad).
struct Slot {
  double lx = 0.0;
  double ly = 0.0;
  double dz = 0.0;
  double dyaw = 0.0;
};

/// A formation: one slot per follower. Which follower takes which slot is decided by the
/// config (initially) and by assignment (on a switch).
struct Formation {
  std::string name;
  std::vector<Slot> slots;
};

/// Checks a formation: every value finite, every slot at least `min_separation` (3-D distance,
/// dz included) from the leader at the leader-frame origin and from every other slot, and
/// `min_separation` itself finite and > 0. Returns one message per problem, empty if valid.
/// Not control-loop safe.
std::vector<std::string> validate_formation(const Formation& f, double min_separation);

// Generators for n followers (n <= 0 gives no slots). Leader frame: x forward, y left; dz and
// dyaw are 0. Every pair of slots, and every slot and the leader, are at least `spacing` apart.
// Not control-loop safe.

/// A V opening backwards, arms at +-30 deg from straight back, follower k on rank k/2 + 1 at
/// rank * spacing from the leader, even k on the left arm, odd k on the right.
Formation make_v(int n, double spacing);
/// A column behind the leader: follower k at -(k + 1) * spacing (follower 2 behind follower 1,
/// the paper's Fig. 14b).
Formation make_column(int n, double spacing);
/// A line abreast with the leader: ranks k/2 + 1 at +-rank * spacing, left first.
Formation make_line_abreast(int n, double spacing);
/// Followers evenly spaced on a circle of `radius` around the leader, the first straight behind.
/// Neighbours are 2 r sin(pi/n) apart: see circle_radius_for().
Formation make_circle(int n, double radius);
/// The smallest circle radius that keeps n followers `spacing` from each other and the leader.
double circle_radius_for(int n, double spacing);
/// The paper's triangle: rows of an equilateral lattice behind the leader (row r has r + 1
/// places, filled from the middle outwards, left first); n = 2 is the paper's three-drone
/// triangle (two followers behind and beside the leader) and equals make_v(2, spacing).
Formation make_triangle(int n, double spacing);

}  // namespace skein::core
