// Plain records that cross thread boundaries inside skeind: operator requests into the control
// loop, its replies, and flight-log records out of it. All trivially copyable, fixed size, so
// they travel through rt::SpscRing without allocating. A tick record carries the drone's
// DroneRecord (daemon/drone_record.hpp), the one definition of a drone's output of a tick.
#pragma once

#include <cstdint>
#include <cstring>
#include <string_view>
#include <type_traits>

#include "skein/core/supervisor.hpp"
#include "skein/daemon/drone_record.hpp"

namespace skein::config {
struct Config;
}

namespace skein::daemon {

enum class OpKind : std::uint8_t {
  start,       // arg: formation ("" = default), arg2: trajectory ("" = default)
  stop,        // end the mission, land all, idle
  formation,   // arg: formation name; switch with slot assignment while flying
  trajectory,  // arg: trajectory name
  hold,        // every drone holds its position
  land,        // arg: drone name, "" = all
  emergency,   // motors off, all drones
  reload,      // new_config: a validated config built outside the loop
  identify,    // arg: drones (comma-separated, "" = all), arg2: axes ("x,y,z,yaw", "" = all)
};

/// Copies a string into a fixed char field, truncating and NUL-terminating.
template <std::size_t N>
inline void set_field(char (&dst)[N], std::string_view s) noexcept {
  const std::size_t n = s.size() < N - 1 ? s.size() : N - 1;
  std::memcpy(dst, s.data(), n);
  dst[n] = '\0';
}

struct OpRequest {
  std::uint64_t id = 0;  // chosen by the control socket; echoed in the reply
  OpKind kind = OpKind::stop;
  char arg[48] = {};
  char arg2[48] = {};
  // reload only: ownership passes to the loop; the loop hands the config it replaces (or this
  // one, if refused) back in OpReply::release so that the socket thread frees it.
  const config::Config* new_config = nullptr;
};

struct OpReply {
  std::uint64_t id = 0;
  bool accepted = false;
  char reason[160] = {};                    // why refused, or a short note when accepted
  const config::Config* release = nullptr;  // a config for the receiver to delete
};

/// One flight-log record: a header and, by `type`, one of three bodies. The bodies share their
/// storage (a union), so a record is the size of its largest body (the tick's DroneRecord), not
/// of all three: the loop zeroes, fills and copies one per drone per tick into the logger's ring.
/// A body is made active by assigning it whole (`r.event = {}`), then filled.
struct LogRecord {
  enum class Type : std::uint8_t { tick, event, timing } type = Type::tick;
  std::int64_t t_ns = 0;  // CLOCK_MONOTONIC
  std::uint32_t tick = 0;
  std::uint16_t drone = 0;         // tick, event: the drone (event: kFleetEvent = the fleet)
  core::FleetState fleet_state{};  // tick, event: the supervisor's fleet state
  /// event: a state change, fault or operator command
  struct Event {
    char kind[24];
    char text[104];
  };
  /// timing: the loop's own figures for this tick
  struct Timing {
    std::int32_t lateness_ns;
    std::int32_t compute_ns;
    bool overrun;
    // A follower daemon (dds.remote_leader): the capture time, on the leader daemon's
    // CLOCK_MONOTONIC, of the remote-leader sample this tick flew by (its source_capture_ns);
    // 0: none (no remote leader, or no sample yet). skein-bench's remote section reads it.
    std::int64_t remote_capture_ns;
  };
  union {
    // tick: the drone's record this tick (ticks.csv: mocap_valid = pose_ok, x/y/z = position,
    // sp_* = setpoint, setpoint_yaw, formation_error = |e| of eq. 5 in the leader frame, rc)
    DroneRecord record{};
    Event event;
    Timing timing;
  };
};
static_assert(std::is_trivially_copyable_v<LogRecord>);

}  // namespace skein::daemon
