// skein-bench: how fast and how tight the daemon is (issue 7). One run measures
//   loop     the real ControlLoop (3 simulated drones flying) at 50/100/500 Hz, SCHED_OTHER and
//            SCHED_FIFO: wake-up lateness p50/p99/max and overruns, beside cyclictest run with
//            the same period and policy (the machine's floor);
//   latency  from a mocap datagram on the wire to the rc datagram it caused on the wire, and the
//            age of the pose when the control law used it (3 drones and the largest fleet);
//   scale    1..N drones at 50 Hz: compute per tick, CPU %, RSS, heap allocations per tick on the
//            loop's thread (counting allocator), page faults of the loop's thread;
//   parse    NatNet frame decode per rigid body, VRPN message decode, Tello state decode.
// Every fleet measurement runs in its own child process (`skein-bench --child ...`): the real
// daemon parts (mocap::Source, tello::FleetIo, ControlStep, ControlLoop, FlightLogger, planner,
// status) wired as skeind wires them, against a real skein-sim process on loopback (own ports).
// Nothing here runs in the control loop; the loop is the daemon's own code.
#include <arpa/inet.h>
#include <fcntl.h>
#include <linux/if_packet.h>
#include <net/ethernet.h>
#include <net/if.h>
#include <netinet/ip.h>
#include <netinet/udp.h>
#include <poll.h>
#include <sched.h>
#include <signal.h>
#include <spdlog/spdlog.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "skein/bench/alloc_counter.hpp"
#include "skein/config/loader.hpp"
#include "skein/core/supervisor.hpp"
#include "skein/daemon/control_loop.hpp"
#include "skein/daemon/fleet_status.hpp"
#include "skein/daemon/flight_log.hpp"
#include "skein/mocap/natnet.hpp"
#include "skein/mocap/source.hpp"
#include "skein/mocap/vrpn.hpp"
#include "skein/sim/natnet_server.hpp"
#include "skein/sim/vrpn_server.hpp"
#include "skein/tello/fleet_io.hpp"
#include "skein/tello/sdk.hpp"

using nlohmann::json;
namespace fs = std::filesystem;

namespace {

// ---- small helpers ----------------------------------------------------------------------------

std::int64_t mono_ns() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}
std::int64_t real_ns() {
  timespec ts;
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}
void sleep_s(double s) {
  std::this_thread::sleep_for(std::chrono::duration<double>(s));
}

struct Stats {
  std::size_t n = 0;
  double p50 = 0, p99 = 0, max = 0, mean = 0;
};
/// Nearest-rank percentiles.
Stats stats_of(std::vector<double> v) {
  Stats s;
  s.n = v.size();
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  auto rank = [&](double p) {
    const auto k = static_cast<std::size_t>(std::ceil(p * static_cast<double>(v.size())));
    return v[std::min(v.size() - 1, k == 0 ? 0 : k - 1)];
  };
  s.p50 = rank(0.50);
  s.p99 = rank(0.99);
  s.max = v.back();
  double sum = 0;
  for (double x : v) sum += x;
  s.mean = sum / static_cast<double>(v.size());
  return s;
}
double r1(double x) {
  return std::round(x * 10.0) / 10.0;
}
json stats_json(const Stats& s) {
  return {
      {"p50", r1(s.p50)}, {"p99", r1(s.p99)}, {"max", r1(s.max)}, {"mean", r1(s.mean)}, {"n", s.n}};
}

std::string first_line(const std::string& s) {
  return s.substr(0, s.find('\n'));
}

std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

/// Jiffies of the whole machine from /proc/stat's "cpu" line: {total, steal}.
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

/// The 1, 5 and 15 minute load averages.
std::string loadavg() {
  std::istringstream in(slurp("/proc/loadavg"));
  std::string a, b, c;
  in >> a >> b >> c;
  return a + " " + b + " " + c;
}

/// Kernel thread ids of this process.
std::set<long> thread_ids() {
  std::set<long> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator("/proc/self/task", ec))
    out.insert(std::strtol(e.path().filename().c_str(), nullptr, 10));
  return out;
}

struct ThreadFaults {
  long minor = 0, major = 0;
};
/// Minor/major page faults of one thread of this process (/proc/self/task/<tid>/stat).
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
/// CPU time of one thread, ns (/proc/self/task/<tid>/schedstat, first field).
double thread_cpu_ns(long tid) {
  const std::string s = slurp("/proc/self/task/" + std::to_string(tid) + "/schedstat");
  return std::strtod(s.c_str(), nullptr);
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

/// Runs a shell command, returns its stdout (and the exit status in `status`).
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

// ---- the lab config ---------------------------------------------------------------------------

// Own ports and server address, so that the bench never meets the integration tests' fixed
// ports (1510/1511/3883/8889/8890/9889/9900). Every address is loopback.
constexpr const char* kServerIp = "127.0.0.251";
constexpr int kCommandPort = 21510, kDataPort = 21511, kVrpnPort = 23883;
constexpr int kTelloLocalPort = 29889, kStatePort = 28890, kDronePort = 28889, kFaultPort = 29900;

/// skein-sim's start grid (sim/lab.cpp start_grid, spacing 1 m): drone i at
/// (-(i / 10), (cols - 1) / 2 - i % 10). The formation "grid" keeps every follower where it took
/// off relative to the leader, so forming up needs no crossing.
void grid_pos(int n, int i, double& x, double& y) {
  const int cols = std::min(n, 10);
  x = -static_cast<double>(i / 10);
  y = (cols - 1) / 2.0 - static_cast<double>(i % 10);
}

std::string lab_yaml(int n, double rate_hz, bool fifo, bool align, const std::string& dir) {
  std::ostringstream y;
  y << "drones:\n";
  for (int i = 1; i <= n; ++i)
    y << "  - {name: uav" << i << ", ip: 127.0.0." << 10 + i << ", body_id: " << i
      << ", body_name: uav" << i << "}\n";
  double x0, y0;
  grid_pos(n, 0, x0, y0);
  y << "leader: uav1\n"
    << "mocap: {protocol: natnet, server_ip: " << kServerIp
    << ", local_ip: 127.0.0.1, command_port: " << kCommandPort << ", data_port: " << kDataPort
    << ", vrpn_port: " << kVrpnPort << ", multicast: false, rate_hz: 120, up_axis: z}\n"
    << "tello: {local_ip: 127.0.0.1, command_local_port: " << kTelloLocalPort
    << ", state_port: " << kStatePort << ", drone_port: " << kDronePort << "}\n"
    << "loop: {rate_hz: " << rate_hz << ", align_to_mocap: " << (align ? "true" : "false")
    << ", sched_fifo: " << (fifo ? "true" : "false") << ", priority: 80}\n"
    << "control:\n"
    << "  xy:  {kp: 60, ki: 8, kd: 30, u_max: 60, nu: 0.7, e_max: 0.3, anti_windup: multi_type, "
       "d_cutoff_hz: 5}\n"
    << "  z:   {kp: 80, ki: 10, kd: 10, u_max: 60, nu: 0.7, e_max: 0.2, anti_windup: multi_type, "
       "d_cutoff_hz: 5}\n"
    << "  yaw: {kp: 80, ki: 5, kd: 0, u_max: 50, nu: 0.7, e_max: 0.3, anti_windup: multi_type}\n"
    << "  takeoff_altitude_m: 1.0\n  form_up_s: 2.0\n";
  if (n == 1)  // no followers: a generated formation with no slots
    y << "formations:\n  grid:\n    generate: {shape: line, spacing: 1.0}\n";
  if (n > 1) {
    y << "formations:\n  grid:\n    slots:\n";
    for (int i = 1; i < n; ++i) {
      double x, yy;
      grid_pos(n, i, x, yy);
      y << "      uav" << i + 1 << ": [" << x - x0 << ", " << yy - y0 << "]\n";
    }
  }
  y << "default_formation: grid\n";
  y << "trajectories:\n"
    << "  circle: {kind: circle, center: [" << x0 << ", " << y0
    << ", 1.0], radius: 0.5, speed: 0.3, yaw_deg: 0, ramp_s: 1.0}\n"
    << "default_trajectory: circle\n"
    << "safety: {geofence_min: [-20, -20, 0], geofence_max: [20, 20, 3]}\n"
    << "control_socket: {path: " << dir << "/skeind.sock}\n"
    << "flight_log: {enabled: true, directory: " << dir << "/flights}\n"
    << "sim: {seed: 1, control: 127.0.0.1:" << kFaultPort << "}\n";
  return y.str();
}

// ---- skein-sim child ----------------------------------------------------------------------------

class SimProcess {
 public:
  /// Starts `sim --config cfg`, stdout into `out_file`; waits for its ready line.
  bool start(const std::string& sim, const std::string& cfg, const std::string& out_file,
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
  ~SimProcess() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGTERM);
    for (int k = 0; k < 100; ++k) {
      int st = 0;
      if (::waitpid(pid_, &st, WNOHANG) == pid_) return;
      sleep_s(0.02);
    }
    ::kill(pid_, SIGKILL);
    int st = 0;
    ::waitpid(pid_, &st, 0);
  }

 private:
  pid_t pid_ = -1;
};

// ---- loopback sniffer (the outside observer)
// ------------------------------------------------------

/// An AF_PACKET socket on `lo` (root only) with kernel receive timestamps: records when every
/// NatNet frame from the mocap server and every "rc" datagram to a drone crossed the loopback.
class Sniffer {
 public:
  struct Rc {
    std::int64_t t_ns;  // CLOCK_REALTIME
    int drone;
  };
  bool open(std::string& why) {
    fd_ = ::socket(AF_PACKET, SOCK_DGRAM, htons(ETH_P_IP));
    if (fd_ < 0) {
      why = std::string("AF_PACKET socket: ") + std::strerror(errno) + " (needs root)";
      return false;
    }
    sockaddr_ll sll{};
    sll.sll_family = AF_PACKET;
    sll.sll_protocol = htons(ETH_P_IP);
    sll.sll_ifindex = static_cast<int>(if_nametoindex("lo"));
    const int on = 1, buf = 8 << 20;
    ::setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on);
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUFFORCE, &buf, sizeof buf);
    if (::bind(fd_, reinterpret_cast<sockaddr*>(&sll), sizeof sll) != 0) {
      why = std::string("bind to lo: ") + std::strerror(errno);
      return false;
    }
    inet_pton(AF_INET, kServerIp, &server_);
    frames_.reserve(1 << 16);
    rc_.reserve(1 << 21);
    thread_ = std::thread([this] { run(); });
    return true;
  }
  ~Sniffer() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    if (fd_ >= 0) ::close(fd_);
  }
  void record(bool on) { recording_.store(on, std::memory_order_release); }
  /// Stop, then read.
  void stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  const std::vector<std::int64_t>& frames() const { return frames_; }
  const std::vector<Rc>& rc() const { return rc_; }
  std::uint64_t kernel_drops() const {
    tpacket_stats st{};
    socklen_t len = sizeof st;
    if (::getsockopt(fd_, SOL_PACKET, PACKET_STATISTICS, &st, &len) != 0) return 0;
    return st.tp_drops;
  }

 private:
  void run() {
    std::uint8_t buf[2048];
    char ctrl[256];
    while (!stop_) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 100) <= 0) continue;
      for (;;) {
        sockaddr_ll from{};
        iovec iov{buf, sizeof buf};
        msghdr m{};
        m.msg_name = &from;
        m.msg_namelen = sizeof from;
        m.msg_iov = &iov;
        m.msg_iovlen = 1;
        m.msg_control = ctrl;
        m.msg_controllen = sizeof ctrl;
        const ssize_t n = ::recvmsg(fd_, &m, MSG_DONTWAIT);
        if (n <= 0) break;
        if (from.sll_pkttype != PACKET_HOST) continue;  // lo shows each packet twice
        if (!recording_.load(std::memory_order_acquire)) continue;
        std::int64_t t = 0;
        for (cmsghdr* c = CMSG_FIRSTHDR(&m); c; c = CMSG_NXTHDR(&m, c))
          if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
            timespec ts;
            std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
            t = static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
          }
        if (t == 0) continue;
        classify(buf, static_cast<std::size_t>(n), t);
      }
    }
  }
  void classify(const std::uint8_t* b, std::size_t n, std::int64_t t) {
    if (n < 20 || (b[0] >> 4) != 4 || b[9] != IPPROTO_UDP) return;
    const std::size_t ihl = static_cast<std::size_t>(b[0] & 0x0f) * 4;
    if (n < ihl + 8 + 3) return;
    in_addr src, dst;
    std::memcpy(&src, b + 12, 4);
    std::memcpy(&dst, b + 16, 4);
    const std::uint8_t* u = b + ihl;
    const int dport = (u[2] << 8) | u[3];
    const std::uint8_t* pay = u + 8;
    const std::size_t plen = n - ihl - 8;
    if (src.s_addr == server_.s_addr && plen >= 2 && pay[0] == 7 && pay[1] == 0) {
      if (frames_.size() < frames_.capacity()) frames_.push_back(t);  // NAT_FRAMEOFDATA
    } else if (dport == kDronePort && std::memcmp(pay, "rc ", 3) == 0) {
      const int last = static_cast<int>(ntohl(dst.s_addr) & 0xff);
      if (rc_.size() < rc_.capacity()) rc_.push_back({t, last - 11});
    }
  }

  int fd_ = -1;
  in_addr server_{};
  std::atomic<bool> stop_{false}, recording_{false};
  std::vector<std::int64_t> frames_;
  std::vector<Rc> rc_;
  std::thread thread_;
};

// ---- one fleet run (child process)
// ----------------------------------------------------------------

struct ChildArgs {
  int drones = 3;
  double rate_hz = 50;
  bool fifo = false;
  double seconds = 10;
  bool sniff = false;
  std::string sim;
  bool align = false;  // loop.align_to_mocap
};

/// The latest value in sorted `v` that is <= t, or -1.
std::int64_t latest_before(const std::vector<std::int64_t>& v, std::int64_t t) {
  auto it = std::upper_bound(v.begin(), v.end(), t);
  return it == v.begin() ? -1 : *(it - 1);
}

json child_run(const ChildArgs& a) {
  using namespace skein;
  char tmpl[] = "/tmp/skein-bench-XXXXXX";
  const char* d = ::mkdtemp(tmpl);
  if (!d) return {{"error", "mkdtemp failed"}};
  const std::string dir = d;
  struct Cleanup {
    std::string dir;
    ~Cleanup() {
      std::error_code ec;
      fs::remove_all(dir, ec);
    }
  } cleanup{dir};

  const std::string yaml = lab_yaml(a.drones, a.rate_hz, a.fifo, a.align, dir);
  { std::ofstream(dir + "/lab.yaml") << yaml; }
  config::LoadResult lr = config::load_config_string(yaml, "bench-lab.yaml");
  if (!lr.ok())  // the first error says it (e.g. the drone limit); the rest follow from it
    return {
        {"error",
         "config rejected: " + config::format_errors({lr.errors.front()}) +
             (lr.errors.size() > 1 ? "(+" + std::to_string(lr.errors.size() - 1) + " more)" : "")}};
  const config::Config cfg = *lr.config;
  const std::size_t n = cfg.drones.size();

  std::unique_ptr<Sniffer> sniffer;
  if (a.sniff) {
    sniffer = std::make_unique<Sniffer>();
    std::string why;
    if (!sniffer->open(why)) return {{"error", why}};
  }
  SimProcess sim;
  {
    std::string why;
    if (!sim.start(a.sim, dir + "/lab.yaml", dir + "/sim.out", why)) return {{"error", why}};
  }

  try {
    // The daemon's wiring (as in daemon.cpp run_daemon), minus the control socket and signals.
    mocap::PoseBuffer poses(n);
    const std::vector<mocap::BodyBinding> bindings =
        mocap::bindings_for(cfg.drones, cfg.mocap.protocol);
    // The daemon's own receive stamp of every frame (inside view of the pose age); declared
    // before the source so that it outlives the receiver thread.
    std::vector<std::int64_t> frame_rx(static_cast<std::size_t>(200 * (a.seconds + 120)));
    std::atomic<std::size_t> n_rx{0};
    rt::FrameSignal frames;  // as in the daemon: wakes an aligned loop; outlives the source
    auto source = mocap::make_source(cfg.mocap, bindings, poses);
    if (!source) return {{"error", "no mocap backend"}};
    source->set_on_frame([&frame_rx, &n_rx, &frames](std::int64_t t) {
      frames.notify(t);
      const std::size_t k = n_rx.load(std::memory_order_relaxed);
      if (k < frame_rx.size()) {
        frame_rx[k] = t;
        n_rx.store(k + 1, std::memory_order_release);
      }
    });
    tello::FleetIo fleet(cfg.drones, cfg.tello, cfg.safety.link_timeout_s);
    rt::SpscRing<daemon::OpRequest> requests(64);
    rt::SpscRing<daemon::OpReply> replies(64);
    daemon::FlightLogOptions lo;
    lo.directory = cfg.flight_log.directory;
    daemon::FlightLogNames ln;
    for (const auto& dr : cfg.drones) ln.drones.push_back(dr.name);
    daemon::FlightLogger logger(lo, ln);
    daemon::FleetStatus status(n);
    daemon::ThreadPlanner planner;
    daemon::ControlStep step(std::make_unique<config::Config>(cfg), planner);
    daemon::LoopIo io;
    io.poses = &poses;
    io.fleet = &fleet;
    io.requests = &requests;
    io.replies = &replies;
    io.log = &logger;
    io.status = &status;
    io.frames = &frames;
    daemon::ControlLoop loop(step, io, cfg.loop, cfg.mocap.rate_hz);

    source->start();
    fleet.start();
    const std::set<long> before = thread_ids();
    loop.start();
    long loop_tid = 0;
    for (long t : thread_ids())
      if (!before.count(t)) loop_tid = t;
    if (loop_tid == 0) return {{"error", "could not find the loop's thread"}};
    const int policy = ::sched_getscheduler(static_cast<pid_t>(loop_tid));

    sleep_s(1.0);  // links: command handshake
    daemon::OpRequest start;
    start.id = 1;
    start.kind = daemon::OpKind::start;
    requests.push(start);
    const auto give_up = mono_ns() + 40'000'000'000LL;
    daemon::OpReply rep;
    bool accepted = false, answered = false;
    while (status.fleet().state != static_cast<std::uint8_t>(core::FleetState::flying)) {
      while (replies.pop(rep)) {
        answered = true;
        accepted = rep.accepted;
        if (!accepted) return {{"error", std::string("start refused: ") + rep.reason}};
      }
      if (mono_ns() > give_up)
        return {{"error", std::string("fleet not flying after 40 s (state ") +
                              core::to_string(static_cast<core::FleetState>(status.fleet().state)) +
                              (answered ? ")" : ", start not answered)")}};
      sleep_s(0.05);
    }
    sleep_s(1.5);  // the leader on its trajectory, followers in formation

    // ---- the measured window ----
    const auto flight = logger.begin_flight(std::int64_t{0});  // time column = monotonic s
    if (!flight) return {{"error", "flight log directory could not be created"}};
    const std::int64_t off0 = real_ns() - mono_ns();
    if (sniffer) sniffer->record(true);
    const std::size_t rx0 = n_rx.load(std::memory_order_acquire);
    const ThreadFaults f0 = thread_faults(loop_tid);
    const double lcpu0 = thread_cpu_ns(loop_tid), cpu0 = process_cpu_s();
    const std::int64_t w0 = mono_ns();
    skein::bench::alloc::start(loop_tid);
    sleep_s(a.seconds);
    const long allocs = skein::bench::alloc::stop();
    const std::int64_t w1 = mono_ns();
    const double lcpu1 = thread_cpu_ns(loop_tid), cpu1 = process_cpu_s();
    const ThreadFaults f1 = thread_faults(loop_tid);
    const std::size_t rx1 = n_rx.load(std::memory_order_acquire);
    if (sniffer) sniffer->record(false);
    const double rss = rss_mb();
    const daemon::FleetView fv = status.fleet();
    logger.end_flight();
    const std::int64_t off1 = real_ns() - mono_ns();

    loop.stop();
    fleet.stop();
    source->stop();
    if (sniffer) sniffer->stop();

    // per-tick records the loop itself wrote (timing.csv: time,tick,lateness_us,compute_us,overrun)
    std::vector<double> late, comp;
    std::vector<std::int64_t> wakes;
    long overruns = 0;
    {
      std::ifstream in(*flight + "/timing.csv");
      std::string line;
      std::getline(in, line);  // header
      while (std::getline(in, line)) {
        double t = 0, l = 0, c = 0;
        unsigned tick = 0;
        int ov = 0;
        if (std::sscanf(line.c_str(), "%lf,%u,%lf,%lf,%d", &t, &tick, &l, &c, &ov) != 5) continue;
        wakes.push_back(static_cast<std::int64_t>(std::llround(t * 1e9)));
        late.push_back(l);
        comp.push_back(c);
        overruns += ov;
      }
    }
    const double wall = static_cast<double>(w1 - w0) * 1e-9;
    json r;
    r["drones"] = n;
    r["rate_hz"] = a.rate_hz;
    r["policy"] = a.fifo ? "fifo" : "other";
    r["policy_granted"] = policy == SCHED_FIFO ? "fifo" : "other";
    r["seconds"] = r1(wall);
    r["ticks"] = late.size();
    r["lateness_us"] = stats_json(stats_of(late));
    r["compute_us"] = stats_json(stats_of(comp));
    r["overruns"] = overruns;
    r["late_wakeups_total"] = fv.late_wakeups;
    r["cpu_pct"] = r1(100.0 * (cpu1 - cpu0) / wall);
    r["loop_cpu_pct"] = r1(100.0 * (lcpu1 - lcpu0) * 1e-9 / wall);
    r["rss_mb"] = r1(rss);
    r["allocs"] = allocs;
    r["allocs_per_tick"] = late.empty() ? 0.0 : static_cast<double>(allocs) / late.size();
    r["loop_minor_faults"] = f1.minor - f0.minor;
    r["loop_major_faults"] = f1.major - f0.major;
    r["mocap_frames"] = rx1 - rx0;
    r["aligned_ticks"] = loop.aligned_ticks();
    r["unaligned_ticks"] = loop.unaligned_ticks();

    // pose age at the law (inside: the daemon's own receive stamps vs the tick's wake time)
    std::vector<std::int64_t> rx(frame_rx.begin(), frame_rx.begin() + static_cast<long>(rx1));
    std::vector<double> age_in;
    for (std::int64_t w : wakes) {
      const std::int64_t m = latest_before(rx, w);
      if (m > 0) age_in.push_back(static_cast<double>(w - m) * 1e-3);
    }
    r["pose_age_inside_us"] = stats_json(stats_of(age_in));

    if (sniffer) {
      // outside: kernel timestamps on lo (CLOCK_REALTIME -> monotonic with the measured offset)
      const std::int64_t off = (off0 + off1) / 2;
      std::vector<std::int64_t> fr;
      for (std::int64_t t : sniffer->frames()) fr.push_back(t - off);
      std::sort(fr.begin(), fr.end());
      std::vector<double> lat, wire, age_out;
      for (const auto& rc : sniffer->rc()) {
        const std::int64_t t = rc.t_ns - off;
        const std::int64_t w = latest_before(wakes, t);
        if (w < 0) continue;
        const std::int64_t m = latest_before(fr, w);
        if (m < 0) continue;
        lat.push_back(static_cast<double>(t - m) * 1e-3);
        wire.push_back(static_cast<double>(t - w) * 1e-3);
      }
      for (std::int64_t w : wakes) {
        const std::int64_t m = latest_before(fr, w);
        if (m > 0) age_out.push_back(static_cast<double>(w - m) * 1e-3);
      }
      r["frame_to_rc_us"] = stats_json(stats_of(lat));
      r["wake_to_rc_us"] = stats_json(stats_of(wire));
      r["pose_age_outside_us"] = stats_json(stats_of(age_out));
      r["rc_datagrams"] = lat.size();
      r["sniffed_frames"] = fr.size();
      r["sniffer_kernel_drops"] = sniffer->kernel_drops();
    }
    return r;
  } catch (const std::exception& e) {
    return {{"error", e.what()}};
  }
}

// ---- cyclictest --------------------------------------------------------------------------------

json cyclictest(double rate_hz, bool fifo, double seconds) {
  const int period_us = static_cast<int>(std::lround(1e6 / rate_hz));
  const std::string cmd = "cyclictest -q -D " + std::to_string(static_cast<int>(seconds)) + " -i " +
                          std::to_string(period_us) + " -t1 -m -h 20000 " +
                          (fifo ? "-p 80 --policy=fifo" : "--policy=other") + " 2>&1";
  int st = 0;
  const std::string out = run_capture(cmd, st);
  std::vector<std::pair<int, long>> hist;
  double max = -1;
  long overflow = 0;
  std::istringstream in(out);
  std::string line;
  while (std::getline(in, line)) {
    int us = 0;
    long cnt = 0;
    if (line.size() > 7 && line[0] != '#' && std::sscanf(line.c_str(), "%d %ld", &us, &cnt) == 2)
      hist.emplace_back(us, cnt);
    else if (line.rfind("# Max Latencies:", 0) == 0)
      max = std::strtod(line.c_str() + 16, nullptr);
    else if (line.rfind("# Histogram Overflows:", 0) == 0)
      overflow = std::strtol(line.c_str() + 22, nullptr, 10);
  }
  long total = overflow;
  for (const auto& [us, c] : hist) total += c;
  if (st != 0 || total == 0 || max < 0)
    return {
        {"error", "cyclictest failed (status " + std::to_string(st) + "): " + out.substr(0, 300)}};
  auto pct = [&](double p) {
    const auto want = static_cast<long>(std::ceil(p * static_cast<double>(total)));
    long acc = 0;
    for (const auto& [us, c] : hist) {
      acc += c;
      if (acc >= want) return static_cast<double>(us);
    }
    return max;
  };
  return {{"p50", pct(0.5)}, {"p99", pct(0.99)}, {"max", max}, {"samples", total}};
}

// ---- parse costs
// ---------------------------------------------------------------------------------

template <typename F>
double ns_per_call(F&& f, long iters) {
  for (long k = 0; k < iters / 10; ++k) f();  // warm up
  const std::int64_t t0 = mono_ns();
  for (long k = 0; k < iters; ++k) f();
  return static_cast<double>(mono_ns() - t0) / static_cast<double>(iters);
}

json parse_costs() {
  using namespace skein;
  json j;
  // NatNet 3.0 FRAMEOFDATA with the decoder's capacity of rigid bodies, encoded by the sim.
  {
    sim::FrameIn f;
    f.frame = 42;
    const int bodies = static_cast<int>(mocap::natnet::Frame::kMaxBodies);
    for (int i = 1; i <= bodies; ++i) {
      sim::NatNetFrameBody b;
      b.id = i;
      b.position = core::Vec3(0.1 * i, -0.2 * i, 1.0);
      f.bodies.push_back(b);
    }
    const auto pkt = sim::encode_frame(mocap::natnet::Version{3, 0}, f);
    auto frame = std::make_unique<mocap::natnet::Frame>();
    long bad = 0;
    const double ns = ns_per_call(
        [&] {
          if (mocap::natnet::decode_frame(pkt, mocap::natnet::Version{3, 0}, *frame).code !=
              mocap::natnet::Errc::ok)
            ++bad;
        },
        20000);
    if (bad || frame->n_bodies != static_cast<std::size_t>(bodies))
      j["natnet_error"] = "decode failed";
    j["natnet_per_body"] = r1(ns / bodies);
    j["natnet_frame_bodies"] = bodies;
  }
  // VRPN: framing + Pos_Quat body of one tracker message.
  {
    const auto msg = sim::VrpnServer::encode_pos_quat(3, 5, core::Vec3(1, 2, 3),
                                                      core::Quat::Identity(), 1, 2, 7);
    mocap::vrpn::Message m;
    mocap::vrpn::PosQuat pq;
    std::string_view err;
    long bad = 0;
    const double ns = ns_per_call(
        [&] {
          if (mocap::vrpn::parse_message(msg, m, err) != mocap::vrpn::Parse::ok ||
              !mocap::vrpn::parse_pos_quat(m.body, pq, err))
            ++bad;
        },
        1'000'000);
    if (bad) j["vrpn_error"] = "decode failed";
    j["vrpn_per_message"] = r1(ns);
  }
  // Tello SDK 2.0 state datagram.
  {
    const std::string s =
        "mid:-1;x:0;y:0;z:0;mpry:0,0,0;pitch:1;roll:-2;yaw:37;vgx:0;vgy:0;vgz:0;templ:62;"
        "temph:65;tof:101;h:100;bat:87;baro:123.45;time:12;agx:-3.00;agy:1.00;agz:-999.00;\r\n";
    tello::StateSample out;
    long bad = 0;
    const double ns = ns_per_call(
        [&] {
          if (!tello::parse_state(s, out)) ++bad;
        },
        1'000'000);
    if (bad) j["tello_error"] = "parse failed";
    j["tello_state"] = r1(ns);
  }
  return j;
}

// ---- the parent: runs everything, prints the table, checks the targets
// ----------------------------

struct Target {
  std::string name;
  double value;
  std::string limit;
  bool pass;
};

json run_child_process(const std::string& self, const ChildArgs& a) {
  std::ostringstream cmd;
  cmd << "'" << self << "' --child --drones " << a.drones << " --rate " << a.rate_hz
      << " --seconds " << a.seconds << " --sim '" << a.sim << "'" << (a.fifo ? " --fifo" : "")
      << (a.sniff ? " --sniff" : "") << (a.align ? " --align" : "");
  std::fprintf(stderr, "skein-bench: %d drones, %g Hz, %s%s%s, %g s ...\n", a.drones, a.rate_hz,
               a.fifo ? "fifo" : "other", a.sniff ? ", sniffing lo" : "",
               a.align ? ", aligned to mocap" : "", a.seconds);
  int st = 0;
  const std::string out = run_capture(cmd.str(), st);
  const auto pos = out.rfind("\n{");
  const std::string last = out.substr(pos == std::string::npos ? 0 : pos + 1);
  try {
    return json::parse(last);
  } catch (const std::exception&) {
    return {{"error", "child produced no result (status " + std::to_string(st) + ")"}};
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"skein-bench: loop timing, latency, scale and parse costs of the Skein daemon"};
  bool quick = false, child = false, fifo = false, sniff = false, align = false;
  double seconds = 0, rate = 50;
  int drones = 3;
  std::string json_path, only = "parse,scale,latency,loop", sim;
  std::vector<int> fleet_sizes = {1, 3, 10, 50, 64, 200};
  app.add_flag("--quick", quick, "3 s samples (CI smoke run)");
  app.add_option("--seconds", seconds, "sample length per measurement (default 10, quick 3)")
      ->check(CLI::Range(1.0, 600.0));
  app.add_option("--json", json_path, "write the results as JSON to this file ('-': stdout)");
  app.add_option("--only", only, "sections to run: parse,scale,latency,loop");
  app.add_option("--sim", sim, "skein-sim binary (default: next to skein-bench)");
  app.add_option("--fleet-sizes", fleet_sizes, "drone counts of the scale section")
      ->delimiter(',')
      ->check(CLI::Range(1, 240));
  auto* ch = app.add_flag("--child", child, "internal: one fleet run, JSON line on stdout");
  ch->group("");
  app.add_option("--drones", drones, "internal (--child)")->group("")->check(CLI::Range(1, 240));
  app.add_option("--rate", rate, "internal (--child)")->group("")->check(CLI::Range(1.0, 1000.0));
  app.add_flag("--fifo", fifo, "internal (--child)")->group("");
  app.add_flag("--sniff", sniff, "internal (--child)")->group("");
  app.add_flag("--align", align, "internal (--child): loop.align_to_mocap")->group("");
  CLI11_PARSE(app, argc, argv);

  if (seconds <= 0) seconds = quick ? 3 : 10;
  std::string self = fs::read_symlink("/proc/self/exe").string();
  if (sim.empty()) sim = (fs::path(self).parent_path() / "skein-sim").string();
  if (!fs::exists(sim)) {
    std::fprintf(stderr, "skein-bench: skein-sim not found at %s (use --sim)\n", sim.c_str());
    return 2;
  }

  if (child) {
    spdlog::set_level(spdlog::level::warn);
    ChildArgs a{drones, rate, fifo, seconds, sniff, sim, align};
    std::printf("\n%s\n", child_run(a).dump().c_str());
    return 0;
  }

  auto want = [&](const char* s) { return only.find(s) != std::string::npos; };
  json out;
  out["quick"] = quick;
  out["seconds_per_sample"] = seconds;
  out["loadavg_at_start"] = loadavg();
  out["cpus"] = std::thread::hardware_concurrency();
  out["loop"] = json::array();
  out["latency_us"] = json::array();
  out["scale"] = json::array();
  std::vector<Target> targets;
  const auto jiffies0 = cpu_jiffies();

  if (want("parse")) {
    std::fprintf(stderr, "skein-bench: parse costs ...\n");
    out["parse_ns"] = parse_costs();
  }
  if (want("scale")) {
    for (int nd : fleet_sizes) {
      const json r = run_child_process(self, {nd, 50, false, seconds, false, sim});
      json s;
      s["drones"] = nd;
      if (r.contains("error")) {
        s["error"] = r["error"];
        for (const char* k :
             {"tick_compute_us", "cpu_pct", "rss_mb", "allocs_per_tick", "loop_page_faults"})
          s[k] = nullptr;
      } else {
        s["tick_compute_us"] = r["compute_us"]["mean"];
        s["tick_compute_p99_us"] = r["compute_us"]["p99"];
        s["cpu_pct"] = r["cpu_pct"];
        s["loop_cpu_pct"] = r["loop_cpu_pct"];
        s["rss_mb"] = r["rss_mb"];
        s["allocs_per_tick"] = r["allocs_per_tick"];
        s["loop_page_faults"] =
            r["loop_minor_faults"].get<long>() + r["loop_major_faults"].get<long>();
        s["ticks"] = r["ticks"];
        s["tick_compute_p50_us"] = r["compute_us"]["p50"];
        targets.push_back({"allocations per tick, " + std::to_string(nd) + " drones",
                           r["allocs_per_tick"].get<double>(), "== 0",
                           r["allocs"].get<long>() == 0});
        targets.push_back({"loop page faults, " + std::to_string(nd) + " drones",
                           s["loop_page_faults"].get<double>(), "== 0",
                           s["loop_page_faults"].get<long>() == 0});
      }
      if (nd == 200) {
        const bool ok = !s.contains("error");
        targets.push_back({"200 drones at 50 Hz: CPU % of one core",
                           ok ? s["cpu_pct"].get<double>() : NAN, "< 25",
                           ok && s["cpu_pct"].get<double>() < 25});
        targets.push_back({"200 drones at 50 Hz: RSS (MB)", ok ? s["rss_mb"].get<double>() : NAN,
                           "< 32", ok && s["rss_mb"].get<double>() < 32});
      }
      out["scale"].push_back(s);
    }
  }
  {
    // Compute per drone: the loop's p50 compute per tick (the mean carries preemptions on a
    // loaded machine) divided by the fleet, at the largest fleet that ran; and the slope between
    // the smallest and the largest fleet (the per-tick fixed cost removed).
    const json* lo = nullptr;
    const json* hi = nullptr;
    for (const auto& s : out["scale"])
      if (!s.contains("error")) {
        if (!lo || s["drones"].get<int>() < (*lo)["drones"].get<int>()) lo = &s;
        if (!hi || s["drones"].get<int>() > (*hi)["drones"].get<int>()) hi = &s;
      }
    if (hi) {
      const int nh = (*hi)["drones"].get<int>();
      const double per = (*hi)["tick_compute_p50_us"].get<double>() / nh;
      targets.push_back({"compute p50 per drone per tick, " + std::to_string(nh) + " drones (us)",
                         r1(per * 100) / 100, "< 2", per < 2.0});
      const int nl = (*lo)["drones"].get<int>();
      if (nh > nl) {
        const double slope = ((*hi)["tick_compute_p50_us"].get<double>() -
                              (*lo)["tick_compute_p50_us"].get<double>()) /
                             (nh - nl);
        out["compute_us_per_added_drone"] = r1(slope * 100) / 100;
        targets.push_back({"compute p50 per added drone, " + std::to_string(nl) + " -> " +
                               std::to_string(nh) + " drones (us)",
                           r1(slope * 100) / 100, "< 2", slope < 2.0});
      }
    }
  }
  if (want("latency")) {
    for (int nd : {3, 64, 200}) {
      const json r = run_child_process(self, {nd, 50, false, seconds, true, sim, true});
      json l;
      l["drones"] = nd;
      l["align_to_mocap"] = true;
      if (r.contains("error")) {
        l["error"] = r["error"];
        for (const char* k : {"p50", "p99", "max", "pose_age_p99_us"}) l[k] = nullptr;
      } else {
        const json& f = r["frame_to_rc_us"];
        l["p50"] = f["p50"];
        l["p99"] = f["p99"];
        l["max"] = f["max"];
        l["pose_age_p99_us"] = r["pose_age_inside_us"]["p99"];
        l["pose_age_outside_p99_us"] = r["pose_age_outside_us"]["p99"];
        l["wake_to_rc_us"] = r["wake_to_rc_us"];
        l["rc_datagrams"] = r["rc_datagrams"];
        l["sniffer_kernel_drops"] = r["sniffer_kernel_drops"];
        l["aligned_ticks"] = r["aligned_ticks"];
        l["unaligned_ticks"] = r["unaligned_ticks"];
      }
      const double limit = nd <= 3 ? 500 : 2000;
      if (nd == 3 || nd == 200) {
        const bool ok = !l.contains("error");
        targets.push_back({"mocap->rc latency p99, " + std::to_string(nd) + " drones (us)",
                           ok ? l["p99"].get<double>() : NAN,
                           "< " + std::to_string(static_cast<int>(limit)),
                           ok && l["p99"].get<double>() < limit});
      }
      out["latency_us"].push_back(l);
    }
  }
  if (want("loop")) {
    // SCHED_OTHER first: a SCHED_FIFO child mlockall()s only itself, but keep the order plain.
    for (bool ff : {false, true})
      for (double hz : {50.0, 100.0, 500.0}) {
        const json r = run_child_process(self, {3, hz, ff, seconds, false, sim});
        std::fprintf(stderr, "skein-bench: cyclictest %g Hz %s ...\n", hz, ff ? "fifo" : "other");
        const json c = cyclictest(hz, ff, seconds);
        json e;
        e["rate_hz"] = hz;
        e["policy"] = ff ? "fifo" : "other";
        e["cyclictest_us"] = c;
        if (r.contains("error")) {
          e["error"] = r["error"];
          e["lateness_us"] = nullptr;
          e["ratio_p99"] = nullptr;
          e["overruns"] = nullptr;
        } else {
          e["policy_granted"] = r["policy_granted"];
          e["lateness_us"] = r["lateness_us"];
          e["overruns"] = r["overruns"];
          e["ticks"] = r["ticks"];
          const double lp99 = r["lateness_us"]["p99"].get<double>();
          const double mean = r["lateness_us"]["mean"].get<double>();
          const bool cok = !c.contains("error");
          const double cp99 = cok ? c["p99"].get<double>() : NAN;
          e["ratio_p99"] = cok && cp99 > 0 ? json(r1(100 * lp99 / cp99) / 100) : json(nullptr);
          const std::string tag =
              std::to_string(static_cast<int>(hz)) + " Hz " + (ff ? "fifo" : "other");
          targets.push_back({"lateness p99 / cyclictest p99, " + tag,
                             cok && cp99 > 0 ? lp99 / cp99 : NAN, "<= 1.5",
                             cok && lp99 <= 1.5 * std::max(cp99, 1.0)});
          const double pct = 100.0 * mean / (1e6 / hz);
          targets.push_back(
              {"mean lateness % of period, " + tag, r1(pct * 100) / 100, "< 3", pct < 3.0});
          if (ff && r["policy_granted"] != "fifo")
            e["note"] = "SCHED_FIFO refused: the loop ran SCHED_OTHER";
        }
        out["loop"].push_back(e);
      }
  }

  {
    // How loaded the machine was: every figure above shares the CPUs with it.
    const auto j1 = cpu_jiffies();
    const double dt = j1.first - jiffies0.first;
    out["loadavg_at_end"] = loadavg();
    out["steal_pct"] = dt > 0 ? r1(100.0 * (j1.second - jiffies0.second) / dt) : 0.0;
  }
  // ---- table ----
  std::ostringstream t;
  char line[256];
  if (out.contains("parse_ns")) {
    const json& p = out["parse_ns"];
    std::snprintf(line, sizeof line,
                  "parse: natnet %.1f ns/body (%d-body frame), vrpn %.1f ns/message, tello state "
                  "%.1f ns\n",
                  p["natnet_per_body"].get<double>(), p["natnet_frame_bodies"].get<int>(),
                  p["vrpn_per_message"].get<double>(), p["tello_state"].get<double>());
    t << line;
  }
  auto num = [](const json& v) { return v.is_number() ? v.get<double>() : NAN; };
  if (!out["scale"].empty()) {
    t << "\nscale (50 Hz)  drones  compute/tick mean/p50 us  cpu %  rss MB  allocs/tick  loop "
         "faults\n";
    for (const auto& s : out["scale"]) {
      if (s.contains("error")) {
        t << "               " << s["drones"]
          << "  not run: " << first_line(s["error"].get<std::string>()) << "\n";
        continue;
      }
      std::snprintf(line, sizeof line,
                    "               %6d  %12.1f / %7.1f  %5.1f  %6.1f  %11.2f  %11ld\n",
                    s["drones"].get<int>(), num(s["tick_compute_us"]),
                    num(s["tick_compute_p50_us"]), num(s["cpu_pct"]), num(s["rss_mb"]),
                    num(s["allocs_per_tick"]), s["loop_page_faults"].get<long>());
      t << line;
    }
  }
  if (!out["latency_us"].empty()) {
    t << "\nlatency (50 Hz, mocap 120 Hz, loop.align_to_mocap on)\n"
         "  drones  frame->rc p50/p99/max us     pose age p99 us  wake->rc p99 us\n";
    for (const auto& l : out["latency_us"]) {
      if (l.contains("error")) {
        t << "  " << l["drones"] << "  not run: " << first_line(l["error"].get<std::string>())
          << "\n";
        continue;
      }
      std::snprintf(line, sizeof line, "  %6d  %7.0f / %7.0f / %7.0f    %15.0f  %15.1f\n",
                    l["drones"].get<int>(), num(l["p50"]), num(l["p99"]), num(l["max"]),
                    num(l["pose_age_p99_us"]), num(l["wake_to_rc_us"]["p99"]));
      t << line;
    }
  }
  if (!out["loop"].empty()) {
    t << "\nloop (3 drones)  Hz  policy  lateness p50/p99/max us   cyclictest p50/p99/max us  "
         "ratio  overruns\n";
    for (const auto& e : out["loop"]) {
      const json& c = e["cyclictest_us"];
      if (e.contains("error")) {
        t << "  " << e["rate_hz"] << " " << e["policy"]
          << " not run: " << first_line(e["error"].get<std::string>()) << "\n";
        continue;
      }
      std::snprintf(line, sizeof line,
                    "            %6.0f  %-6s  %6.1f / %6.1f / %7.1f   %6.0f / %6.0f / %7.0f   "
                    "%5.2f  %8ld%s\n",
                    e["rate_hz"].get<double>(), e["policy"].get<std::string>().c_str(),
                    num(e["lateness_us"]["p50"]), num(e["lateness_us"]["p99"]),
                    num(e["lateness_us"]["max"]), num(c.value("p50", json())),
                    num(c.value("p99", json())), num(c.value("max", json())), num(e["ratio_p99"]),
                    e["overruns"].get<long>(), e.contains("note") ? "  (fifo refused)" : "");
      t << line;
    }
  }
  t << "\nmachine: " << out["cpus"] << " CPUs, load average at start "
    << first_line(out["loadavg_at_start"].get<std::string>()) << ", at end "
    << first_line(out["loadavg_at_end"].get<std::string>()) << ", hypervisor steal "
    << out["steal_pct"] << " % of CPU time during the run\n";
  t << "\ntargets\n";
  json tj = json::array();
  int fails = 0;
  for (const auto& g : targets) {
    std::snprintf(line, sizeof line, "  %-4s %-58s %10.3g  (%s)\n", g.pass ? "PASS" : "FAIL",
                  g.name.c_str(), g.value, g.limit.c_str());
    t << line;
    fails += g.pass ? 0 : 1;
    tj.push_back({{"name", g.name},
                  {"value", std::isnan(g.value) ? json(nullptr) : json(g.value)},
                  {"limit", g.limit},
                  {"pass", g.pass}});
  }
  out["targets"] = tj;
  (json_path == "-" ? std::cerr : std::cout) << t.str();
  if (!json_path.empty()) {
    if (json_path == "-") {
      std::cout << out.dump(2) << "\n";
    } else {
      std::ofstream f(json_path);
      f << out.dump(2) << "\n";
      if (!f) {
        std::fprintf(stderr, "skein-bench: cannot write %s\n", json_path.c_str());
        return 2;
      }
    }
  }
  return 0;
}
