// The one drone action enum of the house: what the supervisor wants sent (core/supervisor.hpp,
// which never emits `stop`), what the operator may request and what a tello::Link sends
// (`namespace tello { using core::Action; }`). Names: core::to_string (supervisor.hpp) and
// tello::action_name (link.hpp), both "none", "takeoff", "land", "emergency", "stop".
#pragma once

#include <cstdint>

namespace skein::core {

/// An action for one drone (the supervisor's are edge-triggered through DroneStatus::action_seq).
enum class Action : std::uint8_t { none, takeoff, land, emergency, stop };

}  // namespace skein::core
