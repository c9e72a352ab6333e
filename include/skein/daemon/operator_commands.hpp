// Operator requests (daemon/protocol.hpp OpRequest, from the control socket or the daemon's
// signals) checked against the running config: names resolved to indices, core::Command built,
// the refusal and acceptance texts (byte for byte what `skeinctl` prints), and the checks a
// reloaded config must pass before the loop swaps it in. The supervisor's own checks
// (core::Supervisor::check) and the effects stay with the caller (daemon/control_step.hpp).
// Control-loop safe (no allocation: the texts go to fixed fields), except where marked.
#pragma once

#include <cstddef>
#include <cstdint>

#include "skein/config/config.hpp"
#include "skein/core/ident_plan.hpp"
#include "skein/core/supervisor.hpp"
#include "skein/daemon/protocol.hpp"

namespace skein::daemon {

/// Formation / trajectory / drone index by name ("" = the config's default formation or
/// trajectory), -1 if none. Control-loop safe.
int find_formation(const config::Config& c, const char* name) noexcept;
/// A trajectory is a config trajectory's index, or kExternalTrajectory: "external", the leader
/// reference from DDS (dds.enabled; core/external_reference.hpp), when no config trajectory has
/// that name.
int find_trajectory(const config::Config& c, const char* name) noexcept;
inline constexpr int kExternalTrajectory = -2;
inline constexpr const char* kExternalTrajectoryName = "external";
/// A trajectory index's name ("external", or "" for none). Control-loop safe.
const char* trajectory_name(const config::Config& c, int trajectory) noexcept;
int find_drone(const config::Config& c, const char* name) noexcept;

/// True if both configs fly the same drones (names, addresses, mocap bodies) and leader.
/// Control-loop safe.
bool same_drones(const config::Config& a, const config::Config& b) noexcept;

/// The first `dds:` field fixed at startup (the bridge, FlightStack's loop_io, ControlStep's
/// cross-daemon and remote-leader parts) that differs between a and b, as its config key
/// ("enabled", "domain", "namespace", "daemon_id", "remote_leader", "follower_daemons", "peers",
/// "interface", "publish_divisor"); nullptr if none does. Control-loop safe (compares only).
const char* dds_difference(const dds::DdsOptions& a, const dds::DdsOptions& b) noexcept;

/// The loop can run c's formations: at most kMaxFormations, each resolved to listed slots
/// (resolve_generated_formations) naming known drones. Else false with the reason in why.
/// Control-loop safe.
bool check_formations(const config::Config& c, char* why, std::size_t n) noexcept;

/// An operator request resolved against the running config.
struct Resolved {
  bool ok = false;  // false: refuse with `text`
  core::Command cmd;
  int formation = -1;   // start, formation
  int trajectory = -1;  // start, trajectory
  char text[160] = {};  // the refusal, or the acceptance text (not for `formation`: planned)
};

/// Names -> indices and the command for every kind but reload (refused "unknown request").
/// Control-loop safe.
Resolved resolve(const OpRequest& r, const config::Config& cfg) noexcept;

/// An `identify` request's drones and axes: masks for core::make_ident_plan.
struct IdentRequest {
  bool ok = false;           // false: refuse with `text`
  std::uint32_t drones = 0;  // bit i: drone i (only the first core::kMaxIdentDrones)
  std::uint8_t axes = 0;     // bit k: core::kAllAxes[k]
  char text[120] = {};
};

/// r.arg: comma-separated drone names ("" = every drone, up to kMaxIdentDrones); r.arg2: axes
/// of x, y, z, yaw ("" = all). Unknown names, or a drone beyond the first kMaxIdentDrones, are
/// refused with a message naming them. Control-loop safe.
IdentRequest resolve_identify(const OpRequest& r, const config::Config& cfg) noexcept;

/// What a reload changes if it is accepted.
struct ReloadCheck {
  const char* refusal = nullptr;  // why not (a literal or `why`); nullptr: accepted
  bool running = false;           // the fleet is neither idle nor landed
  int formation = -1;             // the active formation / trajectory in the new config
  int trajectory = -1;
};

/// The checks on a reloaded config `next` against the running `cur` (active `formation`,
/// `trajectory`) in fleet state `st`; `switch_busy`: a switch or form-up is being planned or
/// flown. Refused, in this order: other drones or leader; a `dds:` section differing in any
/// field fixed at startup (enabled, domain, namespace, daemon_id, remote_leader,
/// follower_daemons, peers, interface, publish_divisor), the reason in `why` naming the field;
/// a busy switch; a bad formation (reason in `why`); the active formation or trajectory gone
/// while running. Control-loop safe.
ReloadCheck check_reload(const config::Config& cur, const config::Config& next, bool switch_busy,
                         core::FleetState st, int formation, int trajectory, char* why,
                         std::size_t n) noexcept;

}  // namespace skein::daemon
