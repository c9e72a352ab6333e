// What a drone's telemetry link says about it: shared by the Tello link (which decides it from
// replies and the state stream) and the supervisor (which acts on it). Pure names only.
#pragma once

#include <cstdint>

namespace skein::core {

enum class LinkState : std::uint8_t { connecting, ok, lost };
enum class FlightStatus : std::uint8_t { landed, taking_off, flying, landing };

/// Cheap, control-loop safe (static strings).
const char* to_string(LinkState s) noexcept;
const char* to_string(FlightStatus s) noexcept;

}  // namespace skein::core
