#include "skein/bench/sim_process.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sched.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>

#include "skein/bench/proc_stats.hpp"

namespace skein::bench {

bool parse_sim_stats(const std::string& reply, SimStats& out, std::string& why) {
  unsigned long long pt = 0, pl = 0, mt = 0, ml = 0;
  double pm = 0, mm = 0;
  int end = 0;
  if (std::sscanf(
          reply.c_str(),
          "ok physics %llu late %llu max_late_ms %lf mocap %llu late %llu max_late_ms %lf%n", &pt,
          &pl, &pm, &mt, &ml, &mm, &end) != 6 ||
      reply.find_first_not_of(" \r\n", static_cast<std::size_t>(end)) != std::string::npos) {
    why = "not a skein-sim stats reply: '" + reply.substr(0, 120) + "'";
    return false;
  }
  out = {pt, pl, mt, ml, pm, mm};
  return true;
}

bool query_sim_stats(int port, SimStats& out, std::string& why) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    why = "socket failed";
    return false;
  }
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(static_cast<std::uint16_t>(port));
  to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  const char q[] = "stats";
  bool ok = false;
  char buf[512];
  if (::sendto(fd, q, sizeof q - 1, 0, reinterpret_cast<const sockaddr*>(&to), sizeof to) < 0) {
    why = "sending 'stats' to the sim failed";
  } else if (pollfd p{fd, POLLIN, 0}; ::poll(&p, 1, 1000) != 1) {
    why = "the sim did not answer 'stats' within 1 s";
  } else if (const ssize_t n = ::recv(fd, buf, sizeof buf - 1, 0); n <= 0) {
    why = "reading the sim's stats reply failed";
  } else {
    ok = parse_sim_stats(std::string(buf, static_cast<std::size_t>(n)), out, why);
  }
  ::close(fd);
  return ok;
}

bool SimProcess::start(const std::string& sim, const std::string& cfg, const std::string& out_file,
                       std::string& why, int fifo_priority) {
  pid_ = ::fork();
  if (pid_ < 0) {
    why = "fork failed";
    return false;
  }
  if (pid_ == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);  // never outlive the bench (it holds the ports)
    if (fifo_priority > 0) {             // inherited by every thread the sim starts
      sched_param sp{};
      sp.sched_priority = fifo_priority;
      (void)::sched_setscheduler(0, SCHED_FIFO, &sp);  // refused: policy() reports "other"
    }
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

std::string SimProcess::policy() const {
  if (pid_ <= 0) return "";
  return ::sched_getscheduler(pid_) == SCHED_FIFO ? "fifo" : "other";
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
