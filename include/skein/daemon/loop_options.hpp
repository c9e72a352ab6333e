// The control loop's own options (rate, mocap alignment, scheduling). Plain values, no YAML:
// the config's `loop:` section IS these options (config::LoopConfig is an alias).
#pragma once

namespace skein::daemon {

struct LoopOptions {
  double rate_hz = 50.0;
  bool align_to_mocap = false;  // start each tick right after a mocap frame arrives
  bool sched_fifo = false;      // SCHED_FIFO (needs CAP_SYS_NICE / LimitRTPRIO)
  int priority = 50;
  // The frame -> rc chain's nice value (-20..19; the mocap receiver, this loop, FleetIo's asio
  // thread: rt::set_nice): their CFS weight when they run SCHED_OTHER (loop.sched_fifo off, or
  // refused). Negative needs CAP_SYS_NICE; refused -> a warning, and they run at nice 0.
  int nice = 0;
  // With align_to_mocap: the wait spins (no syscall) from this long before the expected frame
  // (the last frame's receive time + whole frame periods) to as long after it, instead of
  // sleeping: a halted CPU / vCPU takes tens to hundreds of us to wake. At most 2 x this per
  // tick of one core (0.5 % at 50 Hz for 50 us); 0 = sleep only (rt::wait_aligned,
  // rt::plan_aligned).
  int frame_spin_us = 0;
  // Pipelining (issue #18): the loop hands the rc of the first rc_chunk drones to the I/O
  // thread (FleetIo::rc_ready) while it computes the next 2 x rc_chunk, then 4 x ..., the
  // tick's notify() after the last (200 drones, 32: hand-overs at 32, 96, then notify). The I/O
  // thread sends while the loop computes (on two cores the last rc goes out at ~max(compute, send),
  // not their sum). 0 = off (one notify() per tick).
  int rc_chunk = 32;
  int cpu = -1;  // pin the loop's thread to this CPU (rt::pin_to_cpu); -1 = not pinned
};

}  // namespace skein::daemon
