// The status the daemon publishes to `skeinctl status`: a JSON object the control socket sends
// as {"ok":true,"status":{...}}. The daemon builds it (from the loop's published snapshot, never
// by blocking the loop) with status_json() (daemon/fleet_status.hpp: each drone's object is its
// DroneRecord's to_json); skeinctl prints it with format_status_table(), which tolerates missing
// or extra fields (it reads the wire). The structs below and their to_json() build the schema's
// base fields only: the control socket's tests use them for a canned status.
//
// Schema (units in the names; every field always present when built from these structs):
//   {
//     "state":       string   fleet state name ("idle", "flying", "holding", ...)
//     "formation":   string   active formation name ("" before start)
//     "trajectory":  string   active trajectory name
//     "loop": { "rate_hz": number, "lateness_p99_us": number, "overruns": integer },
//     "counters": { "<reason>": integer, ... }   dropped packets/records by reason
//     "drones": [ {
//         "name": string, "role": "leader"|"follower",
//         "link": string (link state), "flight": string (flight mode),
//         "battery": integer percent (-1 unknown),
//         "mocap_age_ms": number (-1 never seen),
//         "position": [x, y, z] metres (world frame), "yaw": radians,
//         "formation_error_m": number (0 for the leader) } ... ]
//     "page": { "total": integer, "offset": integer, "returned": integer }   only when the
//             request selected drones (StatusQuery): total = drones matched before paging
//   }
#pragma once

#include <nlohmann/json.hpp>

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace skein::daemon {

struct DroneStatus {
  std::string name;
  std::string role = "follower";
  std::string link;
  std::string flight;
  int battery = -1;
  double mocap_age_ms = -1;
  std::array<double, 3> position{0, 0, 0};
  double yaw = 0;
  double formation_error_m = 0;
};

struct LoopStatus {
  double rate_hz = 0;
  double lateness_p99_us = 0;
  std::uint64_t overruns = 0;
};

struct Status {
  std::string state;
  std::string formation;
  std::string trajectory;
  LoopStatus loop;
  std::map<std::string, std::uint64_t> counters;
  std::vector<DroneStatus> drones;
};

/// The schema above. Not control-loop safe (allocates).
nlohmann::json to_json(const Status& s);

/// Which drones a `status` request asks for (`{"cmd":"status","drones":"uav2,uav7",
/// "offset":K,"limit":N}`, `skeinctl status --drone uav2 --offset K --limit N`): the named drones
/// (none: all), in the fleet's order, then `limit` of them (0: all) from the `offset`-th on. A
/// 1000-drone status is ~1 MB of JSON (README "skeind and skeinctl"); a page keeps it small.
struct StatusQuery {
  std::vector<std::string> names;
  std::size_t offset = 0;
  std::size_t limit = 0;
  bool selects() const noexcept { return !names.empty() || offset != 0 || limit != 0; }
};

/// Keeps in status["drones"] the drones `q` selects and adds "page" (schema above). Returns ""
/// or the error naming what is wrong, with `status` unchanged: a name that is no drone of the
/// status, an offset past the drones matched. Not control-loop safe (allocates).
std::string select_drones(nlohmann::json& status, const StatusQuery& q);

/// A readable multi-line table of a status object (as received from the socket). Missing
/// fields print as "?"; never throws on a malformed object.
std::string format_status_table(const nlohmann::json& status);

}  // namespace skein::daemon
