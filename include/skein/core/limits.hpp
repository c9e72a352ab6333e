// The fleet's fixed capacities, declared once: the config loader refuses more, and the control
// loop sizes its fixed records (plan requests, slot tables) with them.
#pragma once

#include <cstddef>

namespace skein::core {

inline constexpr std::size_t kMaxDrones = 1024;      // drones in one config / one plan record
inline constexpr std::size_t kMaxFormations = 64;    // formations in one config / the slot table
inline constexpr std::size_t kMaxTrajectories = 64;  // trajectories in one config
inline constexpr std::size_t kMaxWaypoints = 1000;   // waypoints in one trajectory

}  // namespace skein::core
