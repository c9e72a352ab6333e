// A skein-sim child process for one fleet run: started with the lab's config, its output in a
// file, ready when it prints "skein-sim ready"; SIGTERM (then SIGKILL) when this object goes.
// Not control-loop safe.
#pragma once

#include <sys/types.h>

#include <string>

namespace skein::bench {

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
