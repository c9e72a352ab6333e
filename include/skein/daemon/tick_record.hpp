// What one control-loop tick produces (Outputs) and how its records are made: each drone's
// DroneRecord (once per drone per tick: published as its status view and logged as its
// ticks.csv row), the fleet header, and the flight-log events with their texts (events.csv:
// kinds "command", "state", "mode", "pose_rejected", "reseeded", "binding", "link", "formup").
// Control-loop safe: Outputs is sized at construction (ControlStep::make_outputs) and these
// only fill it; texts go to fixed char fields.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "skein/core/body_binding.hpp"
#include "skein/core/cross_switch.hpp"
#include "skein/core/formation_law.hpp"
#include "skein/core/supervisor.hpp"
#include "skein/daemon/drone_record.hpp"
#include "skein/daemon/fleet_status.hpp"
#include "skein/daemon/protocol.hpp"
#include "skein/tello/fleet_io.hpp"

namespace skein::daemon {

/// The latest action the supervisor wants for a drone; the shell sends it when `seq` changes.
struct ActionOut {
  core::Action action = core::Action::none;
  std::uint32_t seq = 0;
};

/// Everything one tick produces. Sized at construction (make_outputs()); step() only fills.
struct Outputs {
  std::vector<tello::RcCommand> rc;
  std::vector<ActionOut> actions;
  std::vector<DroneView> views;  // each drone's DroneRecord this tick
  FleetView fleet;
  std::vector<OpReply> replies;  // capacity; n_replies used
  std::size_t n_replies = 0;
  std::vector<LogRecord> logs;  // capacity; n_logs used
  std::size_t n_logs = 0;
  std::uint64_t dropped_logs = 0;  // records that did not fit this tick
  // Formation switches across daemons (core/cross_switch.hpp), for the DDS bridge:
  core::SharedSwitch shared_switch;  // the leader's daemon: its switch for the share (id 0: none)
  core::FollowerSample follower;     // a follower daemon: its drones and its ack
};

/// The next free log record of the tick (cleared, stamped), or nullptr (counted in
/// out.dropped_logs) when the tick's records are full. Control-loop safe.
LogRecord* next_log(Outputs& out, std::int64_t now_ns, std::uint32_t tick) noexcept;

/// An events.csv record: `drone` < 0 is the fleet. Texts are cut to the record's fields.
/// Control-loop safe.
void push_event(Outputs& out, std::int64_t now_ns, std::uint32_t tick, core::FleetState st,
                int drone, const char* kind, const char* text) noexcept;

/// The texts of the events. Control-loop safe.
/// "binding": "uav2 bound (streaming id 3)", "uav2 mocap body 'uav2' is not in ...".
void binding_text(char* out, std::size_t n, const char* name, const core::BindingState& b) noexcept;
/// "link": lost % is over the last `window` commands that expect a reply (tello::LinkQuality).
void link_text(char* out, std::size_t n, const tello::LinkQuality& q) noexcept;
/// A supervisor event's kind ("state", "mode", "pose_rejected", "reseeded", "identity",
/// "telemetry") and text; `name` is its drone's name ("" for the fleet), `note` an alert's text
/// (core::Supervisor::note).
const char* supervisor_event_kind(const core::SupervisorEvent& e) noexcept;
void supervisor_event_text(char* out, std::size_t n, const core::SupervisorEvent& e,
                           const char* name, const char* note = "") noexcept;

/// The law's output for a drone this tick (law = false: no law ran).
struct LawTick {
  bool law = false;
  core::LawOutput out;
  double ahead_s = 0.0;  // the set-point is for this long after the tick (the predictor's horizon)
};

/// Drone i's record this tick from its supervisor status, its inputs and the law's output.
/// Control-loop safe.
DroneRecord drone_record(const core::DroneStatus& st, const core::DroneInput& in, bool leader,
                         const LawTick& law, const tello::RcCommand& rc) noexcept;

/// The tick's record of drone i: into out.views[i] (the battery, link quality and last action
/// set from the snapshot are kept) and, as a tick LogRecord, into out.logs. Control-loop safe.
void record_drone(Outputs& out, std::size_t i, const DroneRecord& r, std::int64_t now_ns,
                  std::uint32_t tick, core::FleetState st) noexcept;

}  // namespace skein::daemon
