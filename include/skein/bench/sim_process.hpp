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

class SimProcess {
 public:
  SimProcess() = default;
  SimProcess(const SimProcess&) = delete;
  SimProcess& operator=(const SimProcess&) = delete;
  /// Starts `sim --config cfg`, stdout into `out_file`; waits for its ready line.
  bool start(const std::string& sim, const std::string& cfg, const std::string& out_file,
             std::string& why);
  /// SIGTERM, then SIGKILL after 2 s; waits for it. Idempotent.
  void stop();
  ~SimProcess() { stop(); }
  /// Its process id (-1 when not running): for its CPU time (pid_cpu_s).
  pid_t pid() const noexcept { return pid_; }

 private:
  pid_t pid_ = -1;
};

}  // namespace skein::bench
