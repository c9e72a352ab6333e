// The sections of a bench run, each a series of fleet runs (child processes) turned into the
// entries of the --json output and the targets they are checked against:
//   scale    1..N drones at 50 Hz: compute per tick, CPU %, RSS, allocations, page faults
//   latency  mocap frame -> rc datagram on the wire, aligned loop, 3 / 64 / 200 drones, each
//            under SCHED_OTHER and under SCHED_FIFO
//   loop     3 drones at 50/100/500 Hz (--loop-rates), SCHED_OTHER and SCHED_FIFO, beside
//            cyclictest
// The loop and latency sections run each row once per --dds mode (the DDS bridge off, on, or
// both side by side); each entry says which ("dds").
// Every scale and latency entry carries each daemon thread's CPU ("threads") and the sim's
// ("sim_cpu_pct"); every entry the machine's load around its measurement ("machine").
// Not control-loop safe.
#pragma once

#include <string>
#include <utility>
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
  std::string verdict = {};  // "" : PASS or FAIL by `pass`; else shown instead (e.g. UNDECIDED)
};

/// What every fleet run needs: this binary (for --child), skein-sim, the sample length.
struct RunContext {
  std::string self;
  std::string sim;
  double seconds = 10;
  std::vector<int> latency_sizes = {3, 64, 200};    // fleets of the latency section
  int load_threads = 0;                             // --load: the bench's own busy threads
  int loop_cpu = -1, io_cpu = -1;                   // --pin: loop.cpu, io.cpu of every fleet run
  std::vector<double> loop_rates = {50, 100, 500};  // --loop-rates: the loop section's rates
  /// --dds: the loop and latency sections' runs without the DDS bridge ({false}), with it
  /// ({true}) or both, each off run beside its on run ({false, true}).
  std::vector<bool> dds_modes = {false};
  int nice = 0;  // --nice: loop.nice of every fleet run, and cyclictest's nice in OTHER rows
  int frame_spin_us = -1;   // --frame-spin-us: loop.frame_spin_us of every run (-1: default)
  int rc_chunk = -1;        // --rc-chunk: loop.rc_chunk of every run (-1: default)
  double loop_seconds = 0;  // --loop-seconds: the loop section's sample (0: `seconds`)
};

/// The machine's load around one measurement: the load average at its start and end and the
/// hypervisor's steal (% of all CPU time, /proc/stat) between them.
class LoadSample {
 public:
  LoadSample();  // the start
  /// {"loadavg_start", "loadavg_end", "steal_pct"} (the end is now).
  nlohmann::json end() const;

 private:
  std::string load0_;
  std::pair<double, double> jiffies0_;
};

/// Fills out["scale"] (one entry per fleet size).
void run_scale(const RunContext& c, const std::vector<int>& fleet_sizes, nlohmann::json& out,
               std::vector<Target>& targets);
/// The compute per drone (and per added drone) from out["scale"]; adds
/// out["compute_us_per_added_drone"] when two fleet sizes ran.
void per_drone_targets(nlohmann::json& out, std::vector<Target>& targets);
/// Fills out["latency_us"]: each fleet size once under SCHED_OTHER, once under SCHED_FIFO.
void run_latency(const RunContext& c, nlohmann::json& out);
/// Fills out["floor_us"], one entry per size (bench/send_floor.hpp), each measured four ways:
/// "sendmmsg_us" (bare, SCHED_OTHER sender) and "sendmmsg_fifo_us" (bare, SCHED_FIFO 79 sender);
/// "sendmmsg_lab_us" and "sendmmsg_lab_fifo_us": the same two under a latency row's conditions,
/// the sim's receiver in epoll on the N sockets (SCHED_OTHER, or SCHED_FIFO kSimFifoPriority as
/// the sim runs in a FIFO row) and the bench's sniffer on `lo` ("lab_conditions",
/// "lab_fifo_conditions"; "lab_error" when it could not run, e.g. not root); then floor_ratios.
void run_floor(const std::vector<int>& sizes, nlohmann::json& out);
/// Each latency entry that has a floor entry of its size gains, against the floor of its own
/// policy: "floor_sendmmsg_p99_us" and "floor_ratio_p99" (frame->rc p99 over the bare floor's
/// sendmmsg p99), and "floor_lab_sendmmsg_p99_us" and "floor_lab_ratio_p99" (over the floor
/// under the row's conditions, when it ran). "floor_judged" says which one its target uses:
/// "lab" when it ran, else "bare".
void floor_ratios(nlohmann::json& out);
/// The fleet sizes issue #18 sets the floor-ratio target for: 200 and 1000 drones (no other).
bool floor_target_size(int drones) noexcept;
/// The latency targets of issue #18 from out["latency_us"] (after floor_ratios), for the runs
/// and sizes the issue names, no others: with --load >= 1, frame->rc p99 <= 2x the floor's p99
/// (the floor under the row's own conditions when it ran: floor_judged) under SCHED_FIFO at
/// 200 and at 1000 drones (floor_target_size), and <= 1 ms for 3 drones under SCHED_OTHER;
/// with --load 0 ("idle"), 200 drones <= 1 ms. Every other row's ratio is a figure in the
/// tables (report.cpp), not a target. A SCHED_FIFO row the kernel refused fails its target.
void latency_targets(const RunContext& c, const nlohmann::json& out, std::vector<Target>& targets);
/// Fills out["loop"].
void run_loop(const RunContext& c, nlohmann::json& out, std::vector<Target>& targets);

}  // namespace skein::bench
