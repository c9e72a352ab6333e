// What the machine and this process cost, read from /proc and getrusage: the machine's CPU
// jiffies and load average, this process's threads, one thread's name, page faults and CPU time,
// the process's CPU time and RSS, another process's CPU time (the sim's); and a shell command's
// output (popen). Linux only. Never in the control loop (they read files and allocate).
#pragma once

#include <set>
#include <string>
#include <utility>

namespace skein::bench {

/// A whole file as text ("" when it cannot be read).
std::string slurp(const std::string& path);

/// Sleeps s seconds.
void sleep_s(double s);

/// Jiffies of the whole machine from /proc/stat's "cpu" line: {total, steal}.
std::pair<double, double> cpu_jiffies();

/// The 1, 5 and 15 minute load averages.
std::string loadavg();

/// Kernel thread ids of this process.
std::set<long> thread_ids();

struct ThreadFaults {
  long minor = 0, major = 0;
};
/// Minor/major page faults of one thread of this process (/proc/self/task/<tid>/stat).
ThreadFaults thread_faults(long tid);

/// CPU time of one thread, ns (/proc/self/task/<tid>/schedstat, first field).
double thread_cpu_ns(long tid);

/// One thread's name (/proc/self/task/<tid>/comm, e.g. "skein-loop"; "" when gone).
std::string thread_name(long tid);

/// The CPUs one thread may run on, as the kernel lists them ("0-1", "1"; "" when gone):
/// /proc/self/task/<tid>/status Cpus_allowed_list.
std::string thread_cpus(long tid);

/// CPU time of process `pid`, all its threads (its CPU-time clock, ns precision), s; -1 when gone.
double pid_cpu_s(int pid);

/// User + system CPU time of this process, s.
double process_cpu_s();

/// This process's resident set, MB.
double rss_mb();

/// Runs a shell command, returns its stdout (and the exit status in `status`).
std::string run_capture(const std::string& cmd, int& status);

}  // namespace skein::bench
