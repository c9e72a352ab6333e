// Real-time thread setup (see realtime.hpp).
#include "skein/rt/realtime.hpp"

#include <sched.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstring>

namespace skein::rt {

int lock_memory() noexcept {
  return mlockall(MCL_CURRENT | MCL_FUTURE) == 0 ? 0 : errno;
}

int set_fifo(pthread_t t, int priority) noexcept {
  sched_param sp{};
  sp.sched_priority = priority;
  return pthread_setschedparam(t, SCHED_FIFO, &sp);
}

long this_thread_id() noexcept {
  return static_cast<long>(::syscall(SYS_gettid));
}

int set_nice(long tid, int nice) noexcept {
  if (tid <= 0) return ESRCH;
  if (nice < -20 || nice > 19) return EINVAL;
  return ::setpriority(PRIO_PROCESS, static_cast<id_t>(tid), nice) == 0 ? 0 : errno;
}

int get_nice(long tid) noexcept {
  if (tid <= 0) return INT_MIN;
  errno = 0;
  const int n = ::getpriority(PRIO_PROCESS, static_cast<id_t>(tid));
  return n == -1 && errno != 0 ? INT_MIN : n;
}

long ThreadId::wait(int timeout_ms) const noexcept {
  for (int waited = 0;; ++waited) {
    if (const long t = tid_.load(std::memory_order_acquire); t != 0) return t;
    if (waited >= timeout_ms) return 0;
    timespec ts{0, 1'000'000};
    nanosleep(&ts, nullptr);
  }
}

int set_timer_slack(unsigned long ns) noexcept {
  return prctl(PR_SET_TIMERSLACK, ns, 0, 0, 0) == 0 ? 0 : errno;
}

int pin_to_cpu(pthread_t t, int cpu) noexcept {
  if (cpu < 0 || cpu >= CPU_SETSIZE) return EINVAL;
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  return pthread_setaffinity_np(t, sizeof set, &set);
}

int set_thread_name(pthread_t t, const char* name) noexcept {
  char cut[16];
  std::strncpy(cut, name, sizeof cut - 1);
  cut[sizeof cut - 1] = '\0';
  return pthread_setname_np(t, cut);
}

ChainPriorities chain_priorities(int loop_priority) noexcept {
  auto clamp = [](int p) { return p < 1 ? 1 : (p > 99 ? 99 : p); };
  ChainPriorities c;
  c.loop = clamp(loop_priority);
  c.mocap = clamp(c.loop + 1);
  c.io = clamp(c.loop - 1);
  return c;
}

}  // namespace skein::rt
