// Formations: named sets of follower slots in the leader frame (the l^d of eq. 3 and 5).
// Pure value types; validation is a pure function.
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

}  // namespace skein::core
