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
  natnet_id
};
enum class LossDirection { commands, replies, state };

struct FaultEvent {
  FaultKind kind = FaultKind::stall;
  std::string drone;                      // empty for stall
  core::Vec3 accel = core::Vec3::Zero();  // gust
  double duration_s = 0.0;                // gust, occlude, stall, reboot (silent time)
  LossDirection direction = LossDirection::commands;
  double value = 0.0;  // loss probability, battery percent, natnet_ids streaming id
  std::string text;    // reply: the replacement ("garbage": one garbage byte); natnet_rename: name
  int count = 1;       // reply: how many replies
  double at_s = 0.0;   // scenario time
};

/// Parses one fault line. On failure returns nothing and sets `error` to a message naming what is
/// wrong (e.g. "gust: expected 5 arguments: <drone> <ax> <ay> <az> <duration_s>").
std::optional<FaultEvent> parse_fault(std::string_view line, std::string& error);

/// Loads a scenario file; events sorted by `at`. Throws std::runtime_error naming
/// file:line:col and the problem.
std::vector<FaultEvent> load_scenario(const std::string& path);

}  // namespace skein::sim
