// A skein-sim child process for one fleet run: started with the lab's config, its output in a
// file, ready when it prints "skein-sim ready"; SIGTERM (then SIGKILL) when this object goes.
// Not control-loop safe.
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <string>

namespace skein::bench {

/// skein-sim's own account of keeping up (its fault line's `stats` reply, issue #18): ticks done
/// and ticks that started after the next one was due, since the sim started.
struct SimStats {
  std::uint64_t physics = 0, physics_late = 0, mocap = 0, mocap_late = 0;
  double physics_max_late_ms = 0, mocap_max_late_ms = 0;
};

/// Parses "ok physics T late L max_late_ms M mocap T late L max_late_ms M" (the reply to
/// `stats`). False, with `why`, for anything else.
bool parse_sim_stats(const std::string& reply, SimStats& out, std::string& why);

/// Sends `stats` to the sim's fault endpoint 127.0.0.1:`port` and parses the reply (1 s timeout).
bool query_sim_stats(int port, SimStats& out, std::string& why);

/// The sim's SCHED_FIFO priority in a SCHED_FIFO fleet run (issue #18): the lab is not the thing
/// measured, and at 1000 drones a SCHED_OTHER sim fell behind (its frames came late, so the
/// daemon's figures were the sim's). Below the daemon's chain (the lab's loop.priority 80:
/// mocap 81, loop 80, io 79; rt::chain_priorities), so the sim never delays the daemon; it
/// blocks in epoll between its timers.
inline constexpr int kSimFifoPriority = 70;

class SimProcess {
 public:
  SimProcess() = default;
  SimProcess(const SimProcess&) = delete;
  SimProcess& operator=(const SimProcess&) = delete;
  /// Starts `sim --config cfg`, stdout into `out_file`; waits for its ready line. With
  /// `fifo_priority` > 0 the sim runs SCHED_FIFO at it (all its threads; a refusal leaves it
  /// SCHED_OTHER: policy() says what it got).
  bool start(const std::string& sim, const std::string& cfg, const std::string& out_file,
             std::string& why, int fifo_priority = 0);
  /// "fifo" or "other": what the kernel gave the running sim ("" when it is not running).
  std::string policy() const;
  /// SIGTERM, then SIGKILL after 2 s; waits for it. Idempotent.
  void stop();
  ~SimProcess() { stop(); }
  /// Its process id (-1 when not running): for its CPU time (pid_cpu_s).
  pid_t pid() const noexcept { return pid_; }

 private:
  pid_t pid_ = -1;
};

}  // namespace skein::bench
