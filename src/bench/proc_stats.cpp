#include "skein/bench/proc_stats.hpp"

#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "skein/rt/threads.hpp"

namespace skein::bench {

std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

void sleep_s(double s) {
  std::this_thread::sleep_for(std::chrono::duration<double>(s));
}

std::pair<double, double> cpu_jiffies() {
  std::istringstream in(slurp("/proc/stat"));
  std::string cpu;
  double v[8] = {0, 0, 0, 0, 0, 0, 0, 0};  // user nice system idle iowait irq softirq steal
  in >> cpu;
  double total = 0;
  for (double& x : v) {
    in >> x;
    total += x;
  }
  return {total, v[7]};
}

std::string loadavg() {
  std::istringstream in(slurp("/proc/loadavg"));
  std::string a, b, c;
  in >> a >> b >> c;
  return a + " " + b + " " + c;
}

std::set<long> thread_ids() {
  const std::vector<long> ids = rt::thread_ids();
  return {ids.begin(), ids.end()};
}

ThreadFaults thread_faults(long tid) {
  ThreadFaults f;
  const std::string s = slurp("/proc/self/task/" + std::to_string(tid) + "/stat");
  const auto close = s.rfind(')');
  if (close == std::string::npos) return f;
  std::istringstream in(s.substr(close + 2));
  std::string field;
  // after the comm: state(3) ppid pgrp session tty tpgid flags(9) minflt(10) cminflt majflt(12)
  for (int k = 3; k <= 12 && (in >> field); ++k) {
    if (k == 10) f.minor = std::strtol(field.c_str(), nullptr, 10);
    if (k == 12) f.major = std::strtol(field.c_str(), nullptr, 10);
  }
  return f;
}

double thread_cpu_ns(long tid) {
  const std::string s = slurp("/proc/self/task/" + std::to_string(tid) + "/schedstat");
  return std::strtod(s.c_str(), nullptr);
}

std::string thread_name(long tid) {
  return rt::thread_name(tid);
}

std::string thread_cpus(long tid) {
  std::istringstream in(slurp("/proc/self/task/" + std::to_string(tid) + "/status"));
  std::string line;
  const std::string key = "Cpus_allowed_list:";
  while (std::getline(in, line))
    if (line.rfind(key, 0) == 0) {
      const auto at = line.find_first_not_of(" \t", key.size());
      return at == std::string::npos ? "" : line.substr(at);
    }
  return "";
}

double pid_cpu_s(int pid) {
  // The process's CPU-time clock (every thread, exited ones too) in ns: /proc/<pid>/stat's
  // utime + stime come in clock ticks (10 ms), which a 1 s sample of a light sim reads as 0.
  clockid_t clk{};
  timespec ts{};
  if (::clock_getcpuclockid(static_cast<pid_t>(pid), &clk) != 0 || ::clock_gettime(clk, &ts) != 0)
    return -1;
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double process_cpu_s() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
}

double rss_mb() {
  std::istringstream in(slurp("/proc/self/status"));
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::strtod(line.c_str() + 6, nullptr) / 1024.0;
  return 0;
}

std::string run_capture(const std::string& cmd, int& status) {
  std::string out;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) {
    status = -1;
    return out;
  }
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  status = ::pclose(p);
  return out;
}

}  // namespace skein::bench
