// One fleet measurement, in a child process of its own (`skein-bench --child ...`): the daemon's
// own parts built by daemon::FlightStack exactly as skeind builds them (minus the control socket
// and signals), against a real skein-sim process on loopback (the bench's own ports), flying
// the lab's circle in formation; during the measured window: the loop's per-tick timing (its own
// timing.csv), CPU, RSS, page faults and heap allocations of the loop's thread, the CPU of each of
// the daemon's named threads (skein-mocap, skein-loop, skein-io, skein-log, ...) per tick and in %
// of one core, the sim process's CPU apart, the pose age, and with the sniffer the
// mocap-frame -> rc-datagram latency seen on the wire, split in stages (stages_us). A SCHED_FIFO
// run has the daemon's chain at FIFO (as skeind with loop.sched_fifo) and the sim at
// kSimFifoPriority: the lab is not the thing measured. Not control-loop safe; the loop is the
// daemon's own code.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace skein::daemon {
class FlightStack;
}

namespace skein::bench {

/// A directory removed with everything in it when this goes.
struct TempDir {
  std::string path;
  ~TempDir();
};

/// Waits for every link's `command` handshake (20 s at most), starts the fleet and waits until
/// it flies (40 s at most): "" or why not.
std::string fly_fleet(daemon::FlightStack& stack);

/// CLOCK_REALTIME - CLOCK_MONOTONIC now, ns (the sniffer's kernel stamps are realtime).
std::int64_t real_minus_mono();

/// The per-tick records the loop itself wrote (timing.csv: time,tick,lateness_us,compute_us,
/// overrun,remote_capture_ns).
struct Timing {
  std::vector<double> late, comp;
  std::vector<std::int64_t> wakes;           // the tick's wake, CLOCK_MONOTONIC ns
  std::vector<std::int64_t> remote_capture;  // per tick: remote_capture_ns (0: none)
  long overruns = 0;
};
Timing read_timing(const std::string& path);

/// Ticks whose pose was stale (older than half a frame period `frame_ns` at the wake, from the
/// daemon's own receive stamps `rx`, sorted), by why (issue #18): `frame_just_after` the next
/// frame was on the wire (`wire`, sorted) within 1.5 ms after the wake (the tick started just
/// before its frame: the aligned window's edge), `no_frame` none had been received for 1.5 frame
/// periods (the stream, the sim or the machine stalled: no waiting policy helps), `other` the rest.
/// JSON {n, frame_just_after, no_frame, other}. Not control-loop safe (bench only).
nlohmann::json stale_ticks(const std::vector<std::int64_t>& rx,
                           const std::vector<std::int64_t>& wire,
                           const std::vector<std::int64_t>& wakes, std::int64_t frame_ns);

struct ChildArgs {
  int drones = 3;
  double rate_hz = 50;
  bool fifo = false;
  double seconds = 10;
  bool sniff = false;
  std::string sim;
  bool align = false;      // loop.align_to_mocap
  int loop_cpu = -1;       // loop.cpu (-1: not pinned)
  int io_cpu = -1;         // io.cpu
  int nice = 0;            // loop.nice (the chain's nice under SCHED_OTHER; skein-bench --nice)
  int frame_spin_us = -1;  // loop.frame_spin_us (-1: the config's default; --frame-spin-us)
  int rc_chunk = -1;       // loop.rc_chunk (-1: the config's default; --rc-chunk)
  bool dds = false;        // the DDS bridge on (a dds: section, kBenchDdsDomain, loopback only)
  // > 0: the window alternates loop slices and cyclictest runs of this length (the loop
  // section, bench/interleave.hpp): "lateness_us" pools the ticks outside cyclictest's runs,
  // "cyclictest_us" the runs' histograms (the loop's rate and policy, `nice` under OTHER); the
  // window lasts 2 x seconds (each side gets `seconds`). 0: the window is the loop's alone.
  double cyclictest_slice_s = 0;
};

/// The run itself (in the child): its figures, or {"error": why}.
nlohmann::json child_run(const ChildArgs& a);

/// Runs `self --child ...` for `a` (a line on stderr says which) and parses the JSON line it
/// prints last; {"error": ...} when it printed none.
nlohmann::json run_child_process(const std::string& self, const ChildArgs& a);

}  // namespace skein::bench
