#include "skein/bench/remote_run.hpp"

#include <signal.h>
#include <stdlib.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <vector>

#include "skein/bench/fleet_run.hpp"
#include "skein/bench/lab.hpp"
#include "skein/bench/proc_stats.hpp"
#include "skein/bench/sections.hpp"
#include "skein/bench/sim_process.hpp"
#include "skein/bench/sniffer.hpp"
#include "skein/bench/stats.hpp"
#include "skein/config/loader.hpp"
#include "skein/daemon/flight_stack.hpp"
#include "skein/rt/clock.hpp"
#if SKEIN_WITH_DDS
#include <dds/dds.h>

#include <thread>

#include "skein/dds/bridge.hpp"
#include "skein/dds/loopback.hpp"
#include "skein/dds/messages.hpp"
#include "skein/dds/names.hpp"
#endif

namespace skein::bench {

using nlohmann::json;

#if SKEIN_WITH_DDS
namespace {

const char* const kLoopbackUri = dds::kLoopbackCycloneUri;

/// `y` without its line that starts with `start` (false: none).
bool drop_line(std::string& y, const std::string& start) {
  const auto p = y.find(start);
  if (p == std::string::npos) return false;
  y.erase(p, y.find('\n', p) + 1 - p);
  return true;
}
bool replace_all(std::string& y, const std::string& from, const std::string& to) {
  bool any = false;
  for (auto p = y.find(from); p != std::string::npos; p = y.find(from, p + to.size())) {
    y.replace(p, from.size(), to);
    any = true;
  }
  return any;
}

/// The four-drone lab (the sim's config) split into daemon A's and daemon B's: "" or why not.
std::string split_lab(const std::string& lab, std::string& a, std::string& b) {
  a = lab, b = lab;
  bool ok = drop_line(a, "  - {name: uav3,") && drop_line(a, "  - {name: uav4,") &&
            drop_line(a, "      uav3: [") && drop_line(a, "      uav4: [") &&
            replace_all(a, "/flights}", "/flights-a}") && replace_all(a, "/skeind.sock", "/a.sock");
  ok = ok && drop_line(b, "  - {name: uav1,") && drop_line(b, "  - {name: uav2,") &&
       drop_line(b, "      uav2: [") && drop_line(b, "leader: uav1") &&
       replace_all(b, "local_ip: 127.0.0.1", "local_ip: 127.0.0.3") &&
       replace_all(b, "/flights}", "/flights-b}") && replace_all(b, "/skeind.sock", "/b.sock");
  if (!ok) return "the bench lab's config changed: the remote section cannot split it";
  a += dds_section(kRemoteDomain, "a", nullptr);
  b += dds_section(kRemoteDomain, "b", "uav1");
  return "";
}

std::unique_ptr<config::Config> load(const std::string& yaml, const char* name, std::string& why) {
  config::LoadResult lr = config::load_config_string(yaml, name);
  if (!lr.ok()) {
    why =
        std::string("config ") + name + " rejected: " + config::format_errors({lr.errors.front()});
    return nullptr;
  }
  return std::make_unique<config::Config>(*lr.config);
}

constexpr std::int64_t kFrameMatchNs = 4'000'000;  // half a 120 Hz frame period

/// The first value in sorted `v` that is >= t, or -1.
std::int64_t first_after(const std::vector<std::int64_t>& v, std::int64_t t) {
  const auto it = std::lower_bound(v.begin(), v.end(), t);
  return it == v.end() ? -1 : *it;
}

/// The figures from what the window recorded: B's ticks, the sniffed rc to B's drones
/// (sniffer drone index 2, 3 = uav3, uav4) and NatNet frames (realtime; `off` = real - mono).
json figures(const Timing& tm, const Sniffer& sn, std::int64_t off) {
  std::vector<std::int64_t> fr;
  for (std::int64_t t : sn.frames()) fr.push_back(t - off);
  std::sort(fr.begin(), fr.end());
  std::vector<double> cap_rc, rx_rc, cap_wake, wake_rc;
  std::size_t unused = 0, n_rc = 0;
  for (const auto& d : sn.rc()) {
    if (d.drone != 2 && d.drone != 3) continue;  // A's drones' rc
    ++n_rc;
    const std::int64_t t = d.t_ns - off;
    const auto it = std::upper_bound(tm.wakes.begin(), tm.wakes.end(), t);
    if (it == tm.wakes.begin()) continue;
    const auto k = static_cast<std::size_t>(it - tm.wakes.begin() - 1);
    const std::int64_t c = tm.remote_capture[k];
    if (c <= 0) {
      ++unused;
      continue;
    }
    cap_rc.push_back(static_cast<double>(t - c) * 1e-3);
    cap_wake.push_back(static_cast<double>(tm.wakes[k] - c) * 1e-3);
    wake_rc.push_back(static_cast<double>(t - tm.wakes[k]) * 1e-3);
    // That frame on the wire: the first sniffed after its capture (the lab's mocap_latency_s
    // is 0: a frame leaves the sim at its capture time plus the sim thread's wake-up).
    const std::int64_t f = first_after(fr, c);
    if (f > 0 && f - c < kFrameMatchNs && f <= tm.wakes[k])
      rx_rc.push_back(static_cast<double>(t - f) * 1e-3);
  }
  json r;
  r["frame_wire_to_b_rc_us"] = stats_json(stats_of(rx_rc));
  r["capture_to_b_rc_us"] = stats_json(stats_of(cap_rc));
  r["stages_us"] = {{"capture_to_b_wake", stats_json(stats_of(cap_wake))},
                    {"b_wake_to_rc", stats_json(stats_of(wake_rc))}};
  r["b_rc_datagrams"] = n_rc;
  r["b_rc_without_sample"] = unused;
  r["b_ticks"] = tm.wakes.size();
  return r;
}

/// A plain reader of A's leader share in B's process (its own participant on B's domain, after
/// B's bridge made it): per share received while recording, its age at A's send
/// (age_at_send_ns) and capture -> here (this thread's receive time - capture_monotonic_ns, one
/// clock on one machine). Both are independent of B's tick phase, which capture_to_b_rc_us is
/// not: B flies a share at its next tick, wherever A's ticks fall in B's period.
class ShareProbe {
 public:
  bool open(std::string& why) {
    part_ = dds_create_participant(static_cast<dds_domainid_t>(kRemoteDomain), nullptr, nullptr);
    if (part_ < 0) return fail(why, "participant", part_);
    const std::string name = dds::dds_topic(dds::fleet_topic("/skein", "leader/share"));
    const dds_entity_t t = dds_create_topic(part_, &skein_msgs_msg_dds__LeaderShare__desc,
                                            name.c_str(), nullptr, nullptr);
    if (t < 0) return fail(why, "topic", t);
    dds_qos_t* q = dds_create_qos();
    dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 8);
    reader_ = dds_create_reader(part_, t, q, nullptr);
    dds_delete_qos(q);
    if (reader_ < 0) return fail(why, "reader", reader_);
    ws_ = dds_create_waitset(part_);
    const dds_entity_t c = dds_create_readcondition(reader_, DDS_ANY_STATE);
    if (ws_ < 0 || c < 0 || dds_waitset_attach(ws_, c, reader_) < 0)
      return fail(why, "waitset", ws_ < 0 ? ws_ : c);
    thread_ = std::thread([this] { run(); });
    return true;
  }
  ~ShareProbe() {
    stop_.store(true);
    if (ws_ > 0) dds_waitset_set_trigger(ws_, true);
    if (thread_.joinable()) thread_.join();
    if (part_ > 0) dds_delete(part_);
  }
  void record(bool on) { recording_.store(on); }
  /// After record(false) and a moment: the figures (p50/p99/max/mean/n).
  json figures() {
    stop_.store(true);
    if (ws_ > 0) dds_waitset_set_trigger(ws_, true);
    if (thread_.joinable()) thread_.join();
    return {{"age_at_a_send_us", stats_json(stats_of(age_))},
            {"capture_to_share_at_b_us", stats_json(stats_of(rx_))}};
  }

 private:
  bool fail(std::string& why, const char* what, dds_entity_t e) {
    why = std::string("share probe: ") + what + ": " + dds_strretcode(e);
    return false;
  }
  void run() {
    while (!stop_.load()) {
      dds_waitset_wait(ws_, nullptr, 0, DDS_MSECS(100));
      constexpr std::size_t kMax = 8;
      void* samples[kMax] = {};
      dds_sample_info_t infos[kMax];
      const dds_return_t n = dds_take(reader_, samples, infos, kMax, kMax);
      if (n <= 0) continue;
      const std::int64_t now = rt::mono_ns();
      for (dds_return_t k = 0; k < n; ++k) {
        if (!infos[k].valid_data || !recording_.load()) continue;
        const auto& m = *static_cast<const dds::LeaderShareMsg*>(samples[k]);
        age_.push_back(static_cast<double>(m.age_at_send_ns) * 1e-3);
        rx_.push_back(static_cast<double>(now - m.capture_monotonic_ns) * 1e-3);
      }
      dds_return_loan(reader_, samples, n);
    }
  }
  dds_entity_t part_ = 0, reader_ = 0, ws_ = 0;
  std::atomic<bool> stop_{false}, recording_{false};
  std::vector<double> age_, rx_;
  std::thread thread_;
};

/// Daemon A in a process of its own (Cyclone allows one domain of an id per process): forked
/// from the child before B's parts exist; it flies A's fleet and stays until killed. -1: failed.
pid_t start_daemon_a(const config::Config& ca) {
  const pid_t pid = ::fork();
  if (pid != 0) return pid;
  ::prctl(PR_SET_PDEATHSIG, SIGKILL);  // never outlive the bench child
  try {
    daemon::FlightStack a(ca);
    const auto bridge = dds::make_bridge(a);
    a.start_io();
    a.start_loop();
    sleep_s(1.0);  // B's links (the bench child waits for them) before A's start
    if (const std::string why = fly_fleet(a); !why.empty())
      std::fprintf(stderr, "skein-bench: daemon A: %s\n", why.c_str());
    for (;;) sleep_s(1.0);  // until SIGTERM
  } catch (const std::exception& e) {
    std::fprintf(stderr, "skein-bench: daemon A: %s\n", e.what());
  }
  ::_exit(1);
}

void stop_process(pid_t p) {
  if (p <= 0) return;
  ::kill(p, SIGTERM);
  int st = 0;
  ::waitpid(p, &st, 0);
}

json fly_b(const config::Config& cb, double seconds, Sniffer& sniffer) {
  daemon::FlightStack b(cb);
  const auto bridge = dds::make_bridge(b);
  b.start_io();
  b.start_loop();
  const auto flying = static_cast<std::uint8_t>(core::FleetState::flying);
  const auto give_up = rt::mono_ns() + 60'000'000'000LL;
  while (b.status().fleet().state != flying) {
    if (rt::mono_ns() > give_up)
      return {{"error",
               std::string("daemon B not flying after 60 s (state ") +
                   core::to_string(static_cast<core::FleetState>(b.status().fleet().state)) + ")"}};
    sleep_s(0.05);
  }
  sleep_s(1.5);  // B's followers in their slots
  const auto flight = b.logger().begin_flight(std::int64_t{0});
  if (!flight) return {{"error", "B's flight log directory could not be created"}};
  ShareProbe probe;
  std::string probe_why;
  const bool probing = probe.open(probe_why);
  const std::int64_t off0 = real_minus_mono();
  probe.record(true);
  sniffer.record(true);
  const std::int64_t w0 = rt::mono_ns();
  sleep_s(seconds);
  const std::int64_t w1 = rt::mono_ns();
  sniffer.record(false);
  probe.record(false);
  b.logger().end_flight();
  const std::int64_t off1 = real_minus_mono();
  b.stop();
  sniffer.stop();
  json r = figures(read_timing(*flight + "/timing.csv"), sniffer, (off0 + off1) / 2);
  r["seconds"] = r1(static_cast<double>(w1 - w0) * 1e-9);
  r["share"] = probing ? probe.figures() : json{{"error", probe_why}};
  return r;
}

}  // namespace

json remote_child_run(const std::string& sim_bin, double seconds) {
  char tmpl[] = "/tmp/skein-bench-XXXXXX";
  const char* d = ::mkdtemp(tmpl);
  if (!d) return {{"error", "mkdtemp failed"}};
  const TempDir dir{d};
  ::setenv("CYCLONEDDS_URI", kLoopbackUri, 1);
  const std::string lab = lab_yaml(4, 50, false, false, dir.path, -1, -1);
  { std::ofstream(dir.path + "/lab.yaml") << lab; }
  std::string ya, yb, why;
  if (why = split_lab(lab, ya, yb); !why.empty()) return {{"error", why}};
  const auto ca = load(ya, "bench-remote-a.yaml", why);
  const auto cb = ca ? load(yb, "bench-remote-b.yaml", why) : nullptr;
  if (!cb) return {{"error", why}};
  SimProcess sim;
  if (!sim.start(sim_bin, dir.path + "/lab.yaml", dir.path + "/sim.out", why, 0))
    return {{"error", why}};
  const pid_t a = start_daemon_a(*ca);
  if (a < 0) return {{"error", "fork of daemon A failed"}};
  json r;
  Sniffer sniffer;
  if (!sniffer.open(why)) {
    r = {{"error", why}};
  } else {
    try {
      r = fly_b(*cb, seconds, sniffer);
    } catch (const std::exception& e) {
      r = {{"error", e.what()}};
    }
  }
  stop_process(a);
  sim.stop();
  return r;
}

#else  // built without Cyclone DDS: no bridge, no second daemon to follow the first

json remote_child_run(const std::string&, double) {
  return {{"error", "built without Cyclone DDS"}};
}

#endif

void run_remote(const RunContext& c, json& out) {
  const LoadSample load;
  std::ostringstream cmd;
  cmd << "'" << c.self << "' --child-remote --seconds " << c.seconds << " --sim '" << c.sim << "'";
  std::fprintf(stderr,
               "skein-bench: remote leader, daemon A (uav1, uav2) -> B (uav3, uav4), %g s ...\n",
               c.seconds);
  int st = 0;
  const std::string text = run_capture(cmd.str(), st);
  const auto pos = text.rfind("\n{");
  json r;
  try {
    r = json::parse(text.substr(pos == std::string::npos ? 0 : pos + 1));
  } catch (const std::exception&) {
    r = {{"error", "child produced no result (status " + std::to_string(st) + ")"}};
  }
  r["interval"] =
      "capture_to_b_rc_us: each rc datagram to daemon B's drones on lo (kernel stamp) minus the "
      "capture stamp, on daemon A's CLOCK_MONOTONIC, of the leader mocap sample B's tick flew "
      "by (B's timing.csv remote_capture_ns); frame_wire_to_b_rc_us: the same rc minus that "
      "mocap frame on lo (the first NatNet frame sniffed after the capture stamp, within 4 ms); "
      "stages_us: capture -> B's tick wake -> the rc. One machine, one CLOCK_MONOTONIC: across "
      "two machines the figure needs synchronised clocks. share: a plain reader in B's process "
      "(age_at_a_send_us: the share's age when A wrote it; capture_to_share_at_b_us: capture -> "
      "the share read in B's process), independent of B's tick phase: B flies a share at its "
      "next tick, and where A's ticks fall in B's period differs run to run (the loops are not "
      "aligned to each other), so capture_to_b_rc_us carries up to one B period of phase.";
  r["daemons"] = "A: uav1 (leader), uav2; B: uav3, uav4 (dds.remote_leader uav1)";
  r["dds_domain"] = kRemoteDomain;
  r["machine"] = load.end();
  out["remote_leader"] = r;
}

}  // namespace skein::bench
