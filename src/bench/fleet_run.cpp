#include "skein/bench/fleet_run.hpp"

#include <sched.h>
#include <stdlib.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <climits>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <vector>

#include "skein/bench/alloc_count.hpp"
#include "skein/bench/cyclictest.hpp"
#include "skein/bench/interleave.hpp"
#include "skein/bench/lab.hpp"
#include "skein/bench/proc_stats.hpp"
#include "skein/bench/quantile_ci.hpp"
#include "skein/bench/sim_process.hpp"
#include "skein/bench/sniffer.hpp"
#include "skein/bench/stats.hpp"
#include "skein/config/loader.hpp"
#include "skein/core/supervisor.hpp"
#include "skein/daemon/daemon.hpp"
#include "skein/daemon/flight_stack.hpp"
#include "skein/rt/clock.hpp"
#include "skein/rt/realtime.hpp"
#if SKEIN_WITH_DDS
#include "skein/dds/bridge.hpp"
#include "skein/dds/loopback.hpp"
#endif

namespace skein::bench {

using nlohmann::json;
namespace fs = std::filesystem;

TempDir::~TempDir() {
  std::error_code ec;
  fs::remove_all(path, ec);
}

namespace {

/// The daemon's own receive stamp of every frame (inside view of the pose age), written on the
/// source's thread through the stack's on_frame hook. Declared before the stack, so that it
/// outlives the receiver thread.
struct FrameStamps {
  explicit FrameStamps(std::size_t capacity) : t(capacity) {}
  void add(std::int64_t ns) {
    const std::size_t k = n.load(std::memory_order_relaxed);
    if (k < t.size()) {
      t[k] = ns;
      n.store(k + 1, std::memory_order_release);
    }
  }
  std::size_t count() const { return n.load(std::memory_order_acquire); }
  std::vector<std::int64_t> t;
  std::atomic<std::size_t> n{0};
};

/// The thread that is not in `before` (the loop's, just started), or 0.
long new_thread(const std::set<long>& before) {
  long tid = 0;
  for (long t : thread_ids())
    if (!before.count(t)) tid = t;
  return tid;
}

}  // namespace

std::string fly_fleet(daemon::FlightStack& stack) {
  // Every link through its `command` handshake first: on the realistic firmware a `command` can
  // be dropped and is only retried after the reply timeout, so a fixed wait refused the start of
  // 50+ drone fleets ("link is connecting"). 20 s bounds a drone that never answers.
  const auto links_due = rt::mono_ns() + 20'000'000'000LL;
  for (std::size_t i = 0; i < stack.size() && rt::mono_ns() < links_due; ++i)
    while (stack.fleet().telemetry(i).link != core::LinkState::ok && rt::mono_ns() < links_due)
      sleep_s(0.05);
  daemon::OpRequest start;
  start.id = 1;
  start.kind = daemon::OpKind::start;
  stack.requests().push(start);
  const auto give_up = rt::mono_ns() + 40'000'000'000LL;
  daemon::OpReply rep;
  bool answered = false;
  while (stack.status().fleet().state != static_cast<std::uint8_t>(core::FleetState::flying)) {
    while (stack.replies().pop(rep)) {
      answered = true;
      if (!rep.accepted) return std::string("start refused: ") + rep.reason;
    }
    if (rt::mono_ns() > give_up)
      return std::string("fleet not flying after 40 s (state ") +
             core::to_string(static_cast<core::FleetState>(stack.status().fleet().state)) +
             (answered ? ")" : ", start not answered)");
    sleep_s(0.05);
  }
  return "";
}

namespace {

/// One of the daemon's threads, by name: its CPU time and the CPUs it may run on (the pins).
struct ThreadCost {
  double cpu_ns = 0;
  std::string cpus;
  std::string policy;  // "fifo <priority>" or "other"
};

/// "fifo <priority>", "other", or "other nice <n>" (a SCHED_OTHER thread at a nice other than 0:
/// loop.nice, skein-bench --nice).
std::string thread_policy(long tid) {
  sched_param sp{};
  if (::sched_getparam(static_cast<pid_t>(tid), &sp) != 0) return "?";
  if (::sched_getscheduler(static_cast<pid_t>(tid)) == SCHED_FIFO)
    return "fifo " + std::to_string(sp.sched_priority);
  const int nice = rt::get_nice(tid);
  return nice != 0 && nice != INT_MIN ? "other nice " + std::to_string(nice) : "other";
}

/// Each thread of this process whose name starts with "skein-" (the daemon's own,
/// rt::set_thread_name), CPU time summed by name; not the process's main thread ("skein-bench",
/// which only waits) nor anything else the bench runs.
std::map<std::string, ThreadCost> daemon_threads() {
  std::map<std::string, ThreadCost> out;
  const std::string self = thread_name(static_cast<long>(::getpid()));
  for (long t : thread_ids()) {
    const std::string name = thread_name(t);
    if (name.rfind("skein-", 0) != 0 || name == self) continue;
    ThreadCost& c = out[name];
    c.cpu_ns += thread_cpu_ns(t);
    c.cpus = thread_cpus(t);
    c.policy = thread_policy(t);
  }
  return out;
}

/// What the measured window read, before and after.
struct Window {
  std::string flight;               // the flight-log directory of the window
  std::int64_t off0 = 0, off1 = 0;  // CLOCK_REALTIME - CLOCK_MONOTONIC at both ends
  std::int64_t w0 = 0, w1 = 0;
  std::size_t rx0 = 0, rx1 = 0;
  ThreadFaults f0, f1;
  double lcpu0 = 0, lcpu1 = 0, cpu0 = 0, cpu1 = 0, rss = 0;
  double sim0 = -1, sim1 = -1;  // the sim process's CPU time, s
  SimStats ss0, ss1;            // the sim's on-time ticks at both ends (its `stats` reply)
  std::string ss_why;           // empty when both were read
  std::map<std::string, ThreadCost> th0, th1;
  long allocs = 0;
  daemon::FleetView fleet;
};

}  // namespace

std::int64_t real_minus_mono() {
  return rt::clock_ns(CLOCK_REALTIME) - rt::mono_ns();
}

namespace {

/// The loop section's cyclictest slices in the child's window (ChildArgs::cyclictest_slice_s).
struct CtSlices {
  double rate_hz = 0, slice_s = 0;
  bool fifo = false;
  int nice = 0;
  std::vector<Span> spans;  // each cyclictest run, fork to exit (CLOCK_MONOTONIC)
  std::vector<Histogram> hists;
  std::string why;  // the first failed run's reason ("" none)
};

/// `seconds` of loop slices and `seconds` of cyclictest runs, alternating (loop first), each of
/// ct.slice_s. A failed run is said (ct.why) and its time left to the loop.
void run_slices(CtSlices& ct, double seconds) {
  const int n = slice_count(seconds, ct.slice_s);
  const long loops = slice_loops(ct.rate_hz, ct.slice_s);
  for (int k = 0; k < n; ++k) {
    sleep_s(ct.slice_s);
    Histogram h;
    std::string why;
    const std::int64_t t0 = rt::mono_ns();
    const bool ok =
        ct.why.empty() && cyclictest_run(ct.rate_hz, ct.fifo, ct.slice_s, ct.nice, loops, h, why);
    const std::int64_t t1 = rt::mono_ns();
    if (ok) {
      ct.spans.push_back({t0, t1});
      ct.hists.push_back(std::move(h));
    } else {
      if (ct.why.empty()) ct.why = why;
      sleep_s(ct.slice_s);
    }
  }
}

/// The measured window: one flight of the flight log (time column = monotonic s), the sniffer
/// recording, the loop's thread counted; with `ct`, cyclictest's slices in it (run_slices).
/// False: the flight directory could not be created.
bool measure(daemon::FlightStack& stack, Sniffer* sniffer, const FrameStamps& stamps, long loop_tid,
             int sim_pid, double seconds, Window& w, CtSlices* ct) {
  const auto flight = stack.logger().begin_flight(std::int64_t{0});
  if (!flight) return false;
  w.flight = *flight;
  w.off0 = real_minus_mono();
  if (sniffer) sniffer->record(true);
  w.rx0 = stamps.count();
  w.f0 = thread_faults(loop_tid);
  w.th0 = daemon_threads();
  w.sim0 = pid_cpu_s(sim_pid);
  if (!query_sim_stats(kFaultPort, w.ss0, w.ss_why)) w.ss_why = "at the start: " + w.ss_why;
  w.lcpu0 = thread_cpu_ns(loop_tid), w.cpu0 = process_cpu_s();
  w.w0 = rt::mono_ns();
  alloc::start(loop_tid);
  if (ct)
    run_slices(*ct, seconds);
  else
    sleep_s(seconds);
  w.allocs = alloc::stop();
  w.w1 = rt::mono_ns();
  w.lcpu1 = thread_cpu_ns(loop_tid), w.cpu1 = process_cpu_s();
  w.sim1 = pid_cpu_s(sim_pid);
  if (w.ss_why.empty() && !query_sim_stats(kFaultPort, w.ss1, w.ss_why))
    w.ss_why = "at the end: " + w.ss_why;
  w.th1 = daemon_threads();
  w.f1 = thread_faults(loop_tid);
  w.rx1 = stamps.count();
  if (sniffer) sniffer->record(false);
  w.rss = rss_mb();
  w.fleet = stack.status().fleet();
  stack.logger().end_flight();
  w.off1 = real_minus_mono();
  return true;
}

}  // namespace

Timing read_timing(const std::string& path) {
  Timing tm;
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    double t = 0, l = 0, c = 0;
    unsigned tick = 0;
    int ov = 0;
    long long rc = 0;
    if (std::sscanf(line.c_str(), "%lf,%u,%lf,%lf,%d,%lld", &t, &tick, &l, &c, &ov, &rc) < 5)
      continue;
    tm.wakes.push_back(static_cast<std::int64_t>(std::llround(t * 1e9)));
    tm.late.push_back(l);
    tm.comp.push_back(c);
    tm.remote_capture.push_back(static_cast<std::int64_t>(rc));
    tm.overruns += ov;
  }
  return tm;
}

json stale_ticks(const std::vector<std::int64_t>& rx, const std::vector<std::int64_t>& wire,
                 const std::vector<std::int64_t>& wakes, std::int64_t frame_ns) {
  long n = 0, just_after = 0, none = 0, other = 0;
  for (std::int64_t w : wakes) {
    const std::int64_t m = latest_before(rx, w);
    if (m <= 0 || w - m <= frame_ns / 2) continue;
    ++n;
    const auto next = std::upper_bound(wire.begin(), wire.end(), w);
    if (w - m > frame_ns * 3 / 2)
      ++none;
    else if (next != wire.end() && *next - w < 1'500'000)
      ++just_after;
    else
      ++other;
  }
  return {{"n", n}, {"frame_just_after", just_after}, {"no_frame", none}, {"other", other}};
}

namespace {

json figures(const ChildArgs& a, const daemon::FlightStack& stack, int policy, const Window& w,
             const Timing& tm) {
  const double wall = static_cast<double>(w.w1 - w.w0) * 1e-9;
  json r;
  r["drones"] = stack.size();
  r["rate_hz"] = a.rate_hz;
  r["policy"] = a.fifo ? "fifo" : "other";
  r["policy_granted"] = policy == SCHED_FIFO ? "fifo" : "other";
  r["seconds"] = r1(wall);
  r["ticks"] = tm.late.size();
  r["lateness_us"] = stats_json(stats_of(tm.late));
  r["compute_us"] = stats_json(stats_of(tm.comp));
  r["overruns"] = tm.overruns;
  r["late_wakeups_total"] = w.fleet.late_wakeups;
  r["cpu_pct"] = r1(100.0 * (w.cpu1 - w.cpu0) / wall);
  r["loop_cpu_pct"] = r1(100.0 * (w.lcpu1 - w.lcpu0) * 1e-9 / wall);
  r["rss_mb"] = r1(w.rss);
  r["allocs"] = w.allocs;
  r["allocs_per_tick"] =
      tm.late.empty() ? 0.0 : static_cast<double>(w.allocs) / static_cast<double>(tm.late.size());
  r["loop_minor_faults"] = w.f1.minor - w.f0.minor;
  r["loop_major_faults"] = w.f1.major - w.f0.major;
  r["mocap_frames"] = w.rx1 - w.rx0;
  r["aligned_ticks"] = stack.loop().aligned_ticks();
  r["unaligned_ticks"] = stack.loop().unaligned_ticks();
  r["loop_cpu_pinned"] = a.loop_cpu;
  r["io_cpu_pinned"] = a.io_cpu;
  r["nice"] = a.nice;  // loop.nice asked; each thread's own is in threads[].policy
  r["frame_spin_us"] = a.frame_spin_us >= 0 ? a.frame_spin_us : daemon::LoopOptions{}.frame_spin_us;
  r["rc_chunk"] = a.rc_chunk >= 0 ? a.rc_chunk : daemon::LoopOptions{}.rc_chunk;
  // Each daemon thread's cost: CPU us per loop tick and % of one core over the window.
  const double ticks = static_cast<double>(std::max<std::size_t>(tm.late.size(), 1));
  json th = json::object();
  double sum = 0;
  for (const auto& [name, c1] : w.th1) {
    const auto it = w.th0.find(name);
    const double d = c1.cpu_ns - (it == w.th0.end() ? 0.0 : it->second.cpu_ns);
    sum += d;
    th[name] = {{"us_per_tick", r2(d * 1e-3 / ticks)},
                {"cpu_pct", r2(100.0 * d * 1e-9 / wall)},
                {"cpus", c1.cpus},
                {"policy", c1.policy}};
  }
  r["threads"] = th;
  r["daemon_threads_cpu_pct"] = r1(100.0 * sum * 1e-9 / wall);
  r["sim_cpu_pct"] =
      w.sim0 >= 0 && w.sim1 >= 0 ? json(r1(100.0 * (w.sim1 - w.sim0) / wall)) : json(nullptr);
  if (w.ss_why.empty()) {  // over the window; the worst lateness is since the sim started
    r["sim_on_time"] = {{"physics_ticks", w.ss1.physics - w.ss0.physics},
                        {"physics_late", w.ss1.physics_late - w.ss0.physics_late},
                        {"mocap_frames", w.ss1.mocap - w.ss0.mocap},
                        {"mocap_late", w.ss1.mocap_late - w.ss0.mocap_late},
                        {"physics_max_late_ms", w.ss1.physics_max_late_ms},
                        {"mocap_max_late_ms", w.ss1.mocap_max_late_ms}};
  } else {
    r["sim_on_time"] = nullptr;
    r["sim_on_time_note"] = "the sim's stats could not be read " + w.ss_why;
  }
  return r;
}

/// Pose age at the law, inside: the daemon's own receive stamps vs each tick's wake time.
json pose_age_inside(const FrameStamps& stamps, std::size_t rx1, const Timing& tm) {
  std::vector<std::int64_t> rx(stamps.t.begin(), stamps.t.begin() + static_cast<long>(rx1));
  std::vector<double> age_in;
  for (std::int64_t w : tm.wakes) {
    const std::int64_t m = latest_before(rx, w);
    if (m > 0) age_in.push_back(static_cast<double>(w - m) * 1e-3);
  }
  return stats_json(stats_of(age_in));
}

/// Outside: kernel timestamps on lo (CLOCK_REALTIME -> monotonic with the measured offset). The
/// frame -> rc path split in stages (issue #18), each p50/p99/max over the window:
///   frame_to_rx     a frame on the wire -> the receiver thread has decoded it (its stamp)
///   rx_to_wake      that stamp -> the loop's wake (pose_age_inside_us, the same figure)
///   wake_to_first_rc  the wake -> the tick's first rc datagram on the wire (the loop's compute
///                   up to notify(), the asio thread's wake-up, the first sendmmsg)
///   first_to_last_rc  the tick's first -> last rc datagram (the batch itself; the floor's part)
void wire_figures(const Sniffer& sniffer, const Window& win, const FrameStamps& stamps,
                  const Timing& tm, std::int64_t frame_ns, json& r) {
  const std::int64_t off = (win.off0 + win.off1) / 2;
  std::vector<std::int64_t> fr;
  for (std::int64_t t : sniffer.frames()) fr.push_back(t - off);
  std::sort(fr.begin(), fr.end());
  std::vector<double> lat, wire, age_out;
  for (const auto& rc : sniffer.rc()) {
    const std::int64_t t = rc.t_ns - off;
    const std::int64_t w = latest_before(tm.wakes, t);
    if (w < 0) continue;
    const std::int64_t m = latest_before(fr, w);
    if (m < 0) continue;
    lat.push_back(static_cast<double>(t - m) * 1e-3);
    wire.push_back(static_cast<double>(t - w) * 1e-3);
  }
  for (std::int64_t w : tm.wakes) {
    const std::int64_t m = latest_before(fr, w);
    if (m > 0) age_out.push_back(static_cast<double>(w - m) * 1e-3);
  }
  r["frame_to_rc_us"] = stats_json(stats_of(lat));
  r["wake_to_rc_us"] = stats_json(stats_of(wire));
  {
    // Per tick: its first and last rc (the rc are in wire order; a tick's follow its wake).
    std::vector<double> first, spread, rx;
    std::int64_t tick = -1, t_first = 0, t_last = 0;
    auto close_tick = [&] {
      if (tick < 0) return;
      first.push_back(static_cast<double>(t_first - tick) * 1e-3);
      spread.push_back(static_cast<double>(t_last - t_first) * 1e-3);
    };
    for (const auto& rc : sniffer.rc()) {
      const std::int64_t t = rc.t_ns - off;
      const std::int64_t w = latest_before(tm.wakes, t);
      if (w < 0) continue;
      if (w != tick) {
        close_tick();
        tick = w;
        t_first = t;
      }
      t_last = t;
    }
    close_tick();
    for (std::size_t k = win.rx0; k < win.rx1; ++k) {
      const std::int64_t m = latest_before(fr, stamps.t[k]);
      if (m >= 0) rx.push_back(static_cast<double>(stamps.t[k] - m) * 1e-3);
    }
    r["stages_us"] = {{"frame_to_rx", stats_json(stats_of(rx))},
                      {"rx_to_wake", r.value("pose_age_inside_us", json())},
                      {"wake_to_first_rc", stats_json(stats_of(first))},
                      {"first_to_last_rc", stats_json(stats_of(spread))}};
    const std::vector<std::int64_t> rx_all(stamps.t.begin(),
                                           stamps.t.begin() + static_cast<long>(win.rx1));
    r["stale_ticks"] = stale_ticks(rx_all, fr, tm.wakes, frame_ns);
  }
  r["pose_age_outside_us"] = stats_json(stats_of(age_out));
  r["rc_datagrams"] = lat.size();
  r["sniffed_frames"] = fr.size();
  r["sniffer_kernel_drops"] = sniffer.kernel_drops();
}

/// The flight itself, once the lab runs: the stack built, started, flying, measured, stopped.
json fly_and_measure(const ChildArgs& a, const config::Config& cfg, Sniffer* sniffer,
                     const SimProcess& sim) {
  const int sim_pid = sim.pid();
  FrameStamps stamps(static_cast<std::size_t>(200 * (a.seconds + 120)));
  daemon::FlightStackOptions so;
  so.on_frame = [&stamps](std::int64_t t) { stamps.add(t); };
  daemon::FlightStack stack(cfg, so);
  // --dds on: the bridge as skeind runs it (its thread and Cyclone's exist before the loop's,
  // so the loop's thread is still the one new thread start_loop makes).
  std::unique_ptr<daemon::Sidecar> bridge;
#if SKEIN_WITH_DDS
  if (a.dds) bridge = dds::make_bridge(stack);
#endif
  stack.start_io();
  const std::set<long> before = thread_ids();
  stack.start_loop();
  const long loop_tid = new_thread(before);
  if (loop_tid == 0) return {{"error", "could not find the loop's thread"}};
  const int policy = ::sched_getscheduler(static_cast<pid_t>(loop_tid));

  if (const std::string why = fly_fleet(stack); !why.empty()) return {{"error", why}};
  sleep_s(1.5);  // the leader on its trajectory, followers in formation
  Window w;
  CtSlices ct;
  ct.rate_hz = a.rate_hz, ct.slice_s = a.cyclictest_slice_s, ct.fifo = a.fifo;
  ct.nice = a.fifo ? 0 : a.nice;
  if (!measure(stack, sniffer, stamps, loop_tid, sim_pid, a.seconds, w,
               a.cyclictest_slice_s > 0 ? &ct : nullptr))
    return {{"error", "flight log directory could not be created"}};
  stack.stop();
  if (sniffer) sniffer->stop();
  json bridge_stats;
#if SKEIN_WITH_DDS
  if (const auto* b = dynamic_cast<const dds::Bridge*>(bridge.get()))
    bridge_stats = {{"cycles", b->stats().cycles},
                    {"shares", b->stats().shares},
                    {"shares_mid_gap", b->stats().shares_mid_gap}};
#endif
  bridge.reset();

  const Timing tm = read_timing(w.flight + "/timing.csv");
  json r = figures(a, stack, policy, w, tm);
  r["dds"] = a.dds;
  if (!bridge_stats.is_null()) r["dds_bridge"] = bridge_stats;
  r["pose_age_inside_us"] = pose_age_inside(stamps, w.rx1, tm);
  if (a.cyclictest_slice_s > 0) {  // the loop's ticks outside cyclictest's runs, like for like
    const std::vector<double> own = lateness_outside(tm.wakes, tm.late, w.w0, w.w1, ct.spans);
    const std::vector<double> all = lateness_outside(tm.wakes, tm.late, w.w0, w.w1, {});
    std::vector<double> beside;  // the ticks during cyclictest's runs (not judged)
    for (const Span& s : ct.spans)
      for (double v : lateness_outside(tm.wakes, tm.late, s.begin_ns, s.end_ns, {}))
        beside.push_back(v);
    r["lateness_us"] = stats_json(stats_of(own));
    r["ticks"] = own.size();
    r["lateness_beside_cyclictest_us"] = stats_json(stats_of(beside));
    r["ticks_in_window"] = all.size();
    json c = ct.why.empty() ? cyclictest_json(pool(ct.hists)) : json{{"error", ct.why}};
    c["runs"] = ct.hists.size();
    c["loops_per_run"] = slice_loops(a.rate_hz, a.cyclictest_slice_s);
    if (!c.contains("error")) {  // the p99s' intervals and the ratio's verdict (quantile_ci.hpp)
      const QuantileInterval li = quantile_interval(own, 0.99, kRatioConfidenceEach);
      const QuantileInterval ci = quantile_interval(pool(ct.hists), 0.99, kRatioConfidenceEach);
      r["lateness_p99_interval_us"] = interval_json(li, kRatioConfidenceEach);
      c["p99_interval_us"] = interval_json(ci, kRatioConfidenceEach);
      r["ratio_p99_interval"] = ratio_json(judge_ratio(li, ci), kRatioConfidence);
    }
    r["cyclictest_us"] = c;
    r["slice_s"] = a.cyclictest_slice_s;
  }
  if (sniffer)
    wire_figures(*sniffer, w, stamps, tm, static_cast<std::int64_t>(1e9 / cfg.mocap.rate_hz), r);
  // The lab is not the thing measured: a SCHED_FIFO run starts the sim at SCHED_FIFO too
  // (kSimFifoPriority, below the daemon's threads); what it got, beside its on-time ticks.
  r["sim_policy"] = sim.policy();
  return r;
}

}  // namespace

json child_run(const ChildArgs& a) {
  char tmpl[] = "/tmp/skein-bench-XXXXXX";
  const char* d = ::mkdtemp(tmpl);
  if (!d) return {{"error", "mkdtemp failed"}};
  const TempDir dir{d};

  std::string yaml = lab_yaml(a.drones, a.rate_hz, a.fifo, a.align, dir.path, a.loop_cpu, a.io_cpu,
                              a.nice, a.frame_spin_us, a.rc_chunk);
  if (a.dds) {
#if SKEIN_WITH_DDS
    ::setenv("CYCLONEDDS_URI", dds::kLoopbackCycloneUri, 1);
    yaml += dds_section(kBenchDdsDomain, "bench", nullptr);
#else
    return {{"error", "--dds on: skein-bench was built without Cyclone DDS"}};
#endif
  }
  { std::ofstream(dir.path + "/lab.yaml") << yaml; }
  config::LoadResult lr = config::load_config_string(yaml, "bench-lab.yaml");
  if (!lr.ok())  // the first error says it (e.g. the drone limit); the rest follow from it
    return {
        {"error",
         "config rejected: " + config::format_errors({lr.errors.front()}) +
             (lr.errors.size() > 1 ? "(+" + std::to_string(lr.errors.size() - 1) + " more)" : "")}};

  std::unique_ptr<Sniffer> sniffer;
  if (a.sniff) {
    sniffer = std::make_unique<Sniffer>();
    std::string why;
    if (!sniffer->open(why)) return {{"error", why}};
  }
  SimProcess sim;
  {
    std::string why;
    if (!sim.start(a.sim, dir.path + "/lab.yaml", dir.path + "/sim.out", why,
                   a.fifo ? kSimFifoPriority : 0))
      return {{"error", why}};
  }
  json r;
  try {
    r = fly_and_measure(a, *lr.config, sniffer.get(), sim);
  } catch (const std::exception& e) {
    return {{"error", e.what()}};
  }
  sim.stop();  // its last lines written
  return r;
}

json run_child_process(const std::string& self, const ChildArgs& a) {
  std::ostringstream cmd;
  cmd << "'" << self << "' --child --drones " << a.drones << " --rate " << a.rate_hz
      << " --seconds " << a.seconds << " --sim '" << a.sim << "'" << (a.fifo ? " --fifo" : "")
      << (a.sniff ? " --sniff" : "") << (a.align ? " --align" : "") << " --pin loop=" << a.loop_cpu
      << ",io=" << a.io_cpu << " --nice " << a.nice << " --frame-spin-us " << a.frame_spin_us
      << " --rc-chunk " << a.rc_chunk << (a.dds ? " --dds-child" : "");
  if (a.cyclictest_slice_s > 0) cmd << " --cyclictest-slice-s " << a.cyclictest_slice_s;
  std::fprintf(
      stderr, "skein-bench: %d drones, %g Hz, %s%s%s%s%s, %g s%s ...\n", a.drones, a.rate_hz,
      a.fifo ? "fifo" : "other", a.nice != 0 ? (", nice " + std::to_string(a.nice)).c_str() : "",
      a.dds ? ", DDS bridge on" : "", a.sniff ? ", sniffing lo" : "",
      a.align ? ", aligned to mocap" : "", a.seconds,
      a.loop_cpu >= 0 || a.io_cpu >= 0
          ? (", pinned loop=" + std::to_string(a.loop_cpu) + ",io=" + std::to_string(a.io_cpu))
                .c_str()
          : "");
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

}  // namespace skein::bench
