// Real-time setup of a thread: memory locking, SCHED_FIFO, timer slack, CPU affinity, its name.
// Each returns what the OS said (0 or an errno value) and logs nothing: the caller reports. Not
// control-loop safe (syscalls that may block; call them before the loop's first tick), except
// set_timer_slack, which the loop's thread calls on itself at its start.
#pragma once

#include <pthread.h>

#include <atomic>

namespace skein::rt {

/// mlockall(MCL_CURRENT | MCL_FUTURE): no page faults later. 0 or errno.
int lock_memory() noexcept;

/// SCHED_FIFO at `priority` for thread `t` (needs CAP_SYS_NICE / LimitRTPRIO). 0 or the error
/// number pthread_setschedparam returned.
int set_fifo(pthread_t t, int priority) noexcept;

/// The calling thread's kernel thread id (gettid(2)): what setpriority, /proc/<pid>/task and
/// skein-bench's per-thread figures name a thread by.
long this_thread_id() noexcept;

/// Nice value `nice` (-20..19) for kernel thread `tid` (setpriority(PRIO_PROCESS, tid): on Linux
/// the nice value is per thread). Under SCHED_OTHER (CFS) it is the thread's weight,
/// w(nice) = 1024 / 1.25^nice (nice -10: ~9.3x a nice-0 thread's share; a woken thread whose
/// weight is higher preempts the running one sooner), and it is kept if the thread later goes
/// SCHED_FIFO. A value below the thread's current one needs CAP_SYS_NICE (or RLIMIT_NICE). 0 or
/// the errno setpriority gave (EACCES / EPERM refused, EINVAL out of range, ESRCH no such thread).
int set_nice(long tid, int nice) noexcept;

/// Kernel thread `tid`'s nice value, or INT_MIN if it cannot be read (getpriority(2)).
int get_nice(long tid) noexcept;

/// The kernel id of a thread that publishes it itself, for whoever started the thread to set its
/// nice value (a pthread_t does not name a kernel thread). The thread calls publish() first
/// thing; the starter calls wait(). Not control-loop safe (wait() sleeps).
class ThreadId {
 public:
  /// Stores the calling thread's id. Cheap; never blocks.
  void publish() noexcept { tid_.store(this_thread_id(), std::memory_order_release); }
  /// The published id, waiting up to `timeout_ms` for it; 0 if none came.
  long wait(int timeout_ms = 2000) const noexcept;
  /// Forgets it (the thread ended; a restarted thread publishes its new id).
  void clear() noexcept { tid_.store(0, std::memory_order_release); }

 private:
  std::atomic<long> tid_{0};
};

/// The calling thread's timer slack (prctl PR_SET_TIMERSLACK), ns: how late the kernel may
/// wake it to batch timers. 0 or errno.
int set_timer_slack(unsigned long ns) noexcept;

/// Pins thread `t` to CPU `cpu` (pthread_setaffinity_np). 0 or the error number (EINVAL for a
/// CPU out of range or outside the process's cpuset). The loop (loop.cpu) and FleetIo's asio
/// thread (io.cpu) call it, e.g. for an isolated core (isolcpus=).
int pin_to_cpu(pthread_t t, int cpu) noexcept;

/// Names thread `t` (pthread_setname_np; at most 15 characters, longer is cut): what top -H,
/// /proc/<pid>/task/<tid>/comm and skein-bench's per-thread costs show. 0 or the error number.
/// The daemon's threads: skein-mocap, skein-loop, skein-io, skein-log, skein-ctl, skein-plan,
/// skein-ident.
int set_thread_name(pthread_t t, const char* name) noexcept;

/// The SCHED_FIFO priorities of the frame -> rc chain when loop.sched_fifo is on (issue #18),
/// from the loop's own priority P (loop.priority):
///   mocap  P + 1  the receiver (skein-mocap): a frame is decoded and wakes the aligned loop
///                 before anything else runs; its work is bounded by the frame rate;
///   loop   P      the control loop (skein-loop);
///   io     P - 1  FleetIo's asio thread (skein-io), which sends the tick's rc batch: its
///                 receive work (every drone's state) never delays a tick; woken by the loop's
///                 eventfd it runs on the other core at once, or right after the loop's tick.
/// Each clamped to 1..99. The flight log, control socket, planner and identification threads
/// stay SCHED_OTHER. Every one of the three blocks when idle (poll, clock_nanosleep/futex,
/// epoll): none spins. Pure; control-loop safe.
struct ChainPriorities {
  int mocap = 0, loop = 0, io = 0;
};
ChainPriorities chain_priorities(int loop_priority) noexcept;

}  // namespace skein::rt
