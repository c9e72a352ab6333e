// Fault injection for the simulated lab: one line grammar shared by the scenario file and the
// live control endpoint. Pure parsing; the lab applies the events. Never used in a control loop.
//
// Lines (names are drone names from the lab file; numbers are decimal):
//   gust <drone> <ax> <ay> <az> <duration_s>       acceleration (m/s^2, world Z-up) for a while
//   loss <drone> commands|replies|state <p>        drop that direction's datagrams with p in [0,1]
//   reboot <drone> [silent_s]                      motors stop, silent (default 3 s), then back
//                                                  out of SDK mode, landed
//   occlude <drone> <duration_s>                   mocap tracking-valid cleared for a while
//   stall <duration_s>                             the whole mocap stream stops for a while
//   battery <drone> <pct>                          battery set to pct (0..100)
//   reply <drone> <text|garbage> [count]           the drone's next count (default 1) replies
//                                                  are replaced by text (may hold spaces, e.g.
//                                                  `error Motor stop`) or one garbage byte
//   natnet_rename <drone> <new_name>               the simulated Motive renames the drone's body
//                                                  (models-changed bit, then a new MODELDEF)
//   natnet_ids <drone> <id>                        ... gives the drone's body another streaming id
//   dhcp <drone> <ip>                              at the drone's next reboot (`reboot` fault or
//                                                  command, `ap`) it comes back at ip (its socket
//                                                  rebound there, the old address silent); ip is
//                                                  loopback 127.x only (tests never leave it)
//   swap <droneA> <droneB>                         the mocap stream (NatNet and VRPN) swaps the
//                                                  two bodies' poses from now on; again: undone
//   hide <drone> / show <drone>                    the body is missing from the stream altogether
//                                                  (NatNet: not among the frame's rigid bodies, the
//                                                  model definitions unchanged; VRPN: no tracker
//                                                  message), unlike occlude (present, not valid)
//   place <drone> <x> <y> <z> [yaw_deg]            a LANDED drone's body moved to that world
//                                                  position (Z-up, m; z > 0: resting on something)
//                                                  and yaw (default: unchanged); airborne: error
//   up_axis y|z                                    the mocap stream's up axis from now on (what
//                                                  sim.up_axis sets at start)
// Scenario file (YAML): `events: [{at: 2.0, do: "gust uav2 0 1.5 0 1.0"}, ...]`, `at` in seconds
// since the lab started.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "skein/core/geometry.hpp"

namespace skein::sim {

enum class FaultKind {
  gust,
  loss,
  reboot,
  occlude,
  stall,
  battery,
  reply,
  natnet_rename,
  natnet_id,
  dhcp,
  swap,
  hide,
  show,
  place,
  up_axis
};
enum class LossDirection { commands, replies, state };

struct FaultEvent {
  FaultKind kind = FaultKind::stall;
  std::string drone;                      // empty for stall and up_axis
  std::string other;                      // swap: the second drone
  core::Vec3 accel = core::Vec3::Zero();  // gust
  double duration_s = 0.0;                // gust, occlude, stall, reboot (silent time)
  LossDirection direction = LossDirection::commands;
  double value = 0.0;  // loss probability, battery percent, natnet_ids streaming id
  std::string text;    // reply: the replacement ("garbage": one garbage byte); natnet_rename: name
  int count = 1;       // reply: how many replies
  core::Vec3 position = core::Vec3::Zero();  // place: world position (Z-up, m)
  std::optional<double> yaw_deg;             // place: yaw (degrees, CCW); nothing: unchanged
  core::UpAxis up_axis = core::UpAxis::Z;    // up_axis
  double at_s = 0.0;                         // scenario time
};

/// Parses one fault line. On failure returns nothing and sets `error` to a message naming what is
/// wrong (e.g. "gust: expected 5 arguments: <drone> <ax> <ay> <az> <duration_s>").
std::optional<FaultEvent> parse_fault(std::string_view line, std::string& error);

/// True for a dotted IPv4 address in 127.0.0.0/8 (the only addresses the sim's tests may use).
bool is_loopback_ipv4(const std::string& ip) noexcept;

/// Loads a scenario file; events sorted by `at`. Throws std::runtime_error naming
/// file:line:col and the problem.
std::vector<FaultEvent> load_scenario(const std::string& path);

}  // namespace skein::sim
