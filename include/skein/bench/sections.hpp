// The sections of a bench run, each a series of fleet runs (child processes) turned into the
// entries of the --json output and the targets they are checked against:
//   scale    1..N drones at 50 Hz: compute per tick, CPU %, RSS, allocations, page faults
//   latency  mocap frame -> rc datagram on the wire, aligned loop, 3 / 64 / 200 drones
//   loop     3 drones at 50/100/500 Hz, SCHED_OTHER and SCHED_FIFO, beside cyclictest
// Not control-loop safe.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace skein::bench {

/// One figure checked against its limit (a line of the table's "targets", an entry of
/// "targets" in the JSON).
struct Target {
  std::string name;
  double value;
  std::string limit;
  bool pass;
};

/// What every fleet run needs: this binary (for --child), skein-sim, the sample length.
struct RunContext {
  std::string self;
  std::string sim;
  double seconds = 10;
  std::vector<int> latency_sizes = {3, 64, 200};  // fleets of the latency section
};

/// Fills out["scale"] (one entry per fleet size).
void run_scale(const RunContext& c, const std::vector<int>& fleet_sizes, nlohmann::json& out,
               std::vector<Target>& targets);
/// The compute per drone (and per added drone) from out["scale"]; adds
/// out["compute_us_per_added_drone"] when two fleet sizes ran.
void per_drone_targets(nlohmann::json& out, std::vector<Target>& targets);
/// Fills out["latency_us"].
void run_latency(const RunContext& c, nlohmann::json& out, std::vector<Target>& targets);
/// Each latency entry that has a floor entry of its size gains "floor_sendmmsg_p99_us" and
/// "floor_ratio_p99" (its frame->rc p99 over the floor's sendmmsg p99).
void floor_ratios(nlohmann::json& out);
/// Fills out["loop"].
void run_loop(const RunContext& c, nlohmann::json& out, std::vector<Target>& targets);

}  // namespace skein::bench
