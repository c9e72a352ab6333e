#include "skein/bench/sim_process.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include "skein/bench/proc_stats.hpp"

namespace skein::bench {

bool SimProcess::start(const std::string& sim, const std::string& cfg, const std::string& out_file,
                       std::string& why) {
  pid_ = ::fork();
  if (pid_ < 0) {
    why = "fork failed";
    return false;
  }
  if (pid_ == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);  // never outlive the bench (it holds the ports)
    const int fd = ::open(out_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      ::dup2(fd, 1);
      ::dup2(fd, 2);
    }
    ::execl(sim.c_str(), sim.c_str(), "--config", cfg.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  for (int k = 0; k < 200; ++k) {
    const std::string text = slurp(out_file);
    if (text.find("skein-sim ready") != std::string::npos) return true;
    int st = 0;
    if (::waitpid(pid_, &st, WNOHANG) == pid_) {
      pid_ = -1;
      why = "skein-sim exited: " + text;
      return false;
    }
    sleep_s(0.05);
  }
  why = "skein-sim did not get ready in 10 s: " + slurp(out_file);
  return false;
}

void SimProcess::stop() {
  if (pid_ <= 0) return;
  const pid_t p = pid_;
  pid_ = -1;
  ::kill(p, SIGTERM);
  for (int k = 0; k < 100; ++k) {
    int st = 0;
    if (::waitpid(p, &st, WNOHANG) == p) return;
    sleep_s(0.02);
  }
  ::kill(p, SIGKILL);
  int st = 0;
  ::waitpid(p, &st, 0);
}

}  // namespace skein::bench
