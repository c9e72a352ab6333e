#include "skein/bench/sections.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>

#include "skein/bench/cyclictest.hpp"
#include "skein/bench/fleet_run.hpp"
#include "skein/bench/proc_stats.hpp"
#include "skein/bench/send_floor.hpp"
#include "skein/bench/sim_process.hpp"
#include "skein/bench/stats.hpp"

namespace skein::bench {

using nlohmann::json;

LoadSample::LoadSample() : load0_(loadavg()), jiffies0_(cpu_jiffies()) {}

json LoadSample::end() const {
  const auto j1 = cpu_jiffies();
  const double dt = j1.first - jiffies0_.first;
  return {{"loadavg_start", load0_},
          {"loadavg_end", loadavg()},
          {"steal_pct", dt > 0 ? r1(100.0 * (j1.second - jiffies0_.second) / dt) : 0.0}};
}

namespace {

/// The loop section's slice: the loop and cyclictest alternate this long (bench/interleave.hpp).
constexpr double kCyclictestSliceS = 1.0;

/// The figures every fleet entry carries from its run: each daemon thread's CPU, the sim's
/// CPU and its on-time ticks (when it reports them), and the pins the run had.
void copy_costs(const json& r, json& e) {
  for (const char* k :
       {"threads", "daemon_threads_cpu_pct", "sim_cpu_pct", "sim_on_time", "sim_on_time_note",
        "sim_policy", "loop_cpu_pinned", "io_cpu_pinned", "nice", "frame_spin_us", "rc_chunk"})
    if (r.contains(k)) e[k] = r[k];
}

/// The child's arguments for one run of `c` (its pins).
ChildArgs child_args(const RunContext& c, int drones, double hz, bool fifo, bool sniff, bool align,
                     bool dds = false) {
  ChildArgs a{drones, hz, fifo, c.seconds, sniff, c.sim, align};
  a.loop_cpu = c.loop_cpu;
  a.io_cpu = c.io_cpu;
  a.nice = c.nice;
  a.frame_spin_us = c.frame_spin_us;
  a.rc_chunk = c.rc_chunk;
  a.dds = dds;
  return a;
}

/// " dds" for a row with the DDS bridge on (target names), "" without.
std::string dds_tag(bool dds) {
  return dds ? ", dds on" : "";
}

/// One scale entry from a fleet run's figures (its targets added).
json scale_entry(int nd, const json& r, std::vector<Target>& targets) {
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
    s["loop_page_faults"] = r["loop_minor_faults"].get<long>() + r["loop_major_faults"].get<long>();
    s["ticks"] = r["ticks"];
    s["tick_compute_p50_us"] = r["compute_us"]["p50"];
    copy_costs(r, s);
    targets.push_back({"allocations per tick, " + std::to_string(nd) + " drones",
                       r["allocs_per_tick"].get<double>(), "== 0", r["allocs"].get<long>() == 0});
    targets.push_back({"loop page faults, " + std::to_string(nd) + " drones",
                       s["loop_page_faults"].get<double>(), "== 0",
                       s["loop_page_faults"].get<long>() == 0});
  }
  const bool ok = !s.contains("error");
  if (nd == 200) {
    targets.push_back({"200 drones at 50 Hz: CPU % of one core",
                       ok ? s["cpu_pct"].get<double>() : NAN, "< 25",
                       ok && s["cpu_pct"].get<double>() < 25});
    targets.push_back({"200 drones at 50 Hz: RSS (MB)", ok ? s["rss_mb"].get<double>() : NAN,
                       "< 32", ok && s["rss_mb"].get<double>() < 32});
  }
  if (nd == 1000) {  // issue #18 (allocations, page faults and compute per drone: as every size)
    targets.push_back({"1000 drones at 50 Hz: skeind CPU % of one core (sim not counted)",
                       ok ? s["cpu_pct"].get<double>() : NAN, "<= 50",
                       ok && s["cpu_pct"].get<double>() <= 50});
    targets.push_back({"1000 drones at 50 Hz: RSS (MB)", ok ? s["rss_mb"].get<double>() : NAN,
                       "<= 64", ok && s["rss_mb"].get<double>() <= 64});
  }
  return s;
}

}  // namespace

void run_scale(const RunContext& c, const std::vector<int>& fleet_sizes, json& out,
               std::vector<Target>& targets) {
  for (int nd : fleet_sizes) {
    const LoadSample load;
    const json r = run_child_process(c.self, child_args(c, nd, 50, false, false, false));
    json s = scale_entry(nd, r, targets);
    s["machine"] = load.end();
    out["scale"].push_back(s);
  }
}

void per_drone_targets(json& out, std::vector<Target>& targets) {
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

void run_latency(const RunContext& c, json& out) {
  for (int nd : c.latency_sizes)
    for (bool ff : {false, true})
      for (bool dds : c.dds_modes) {
        const LoadSample load;
        const json r = run_child_process(c.self, child_args(c, nd, 50, ff, true, true, dds));
        json l;
        l["drones"] = nd;
        l["policy"] = ff ? "fifo" : "other";
        l["dds"] = dds;
        if (r.contains("dds_bridge")) l["dds_bridge"] = r["dds_bridge"];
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
          l["stages_us"] = r.value("stages_us", json());
          l["stale_ticks"] = r.value("stale_ticks", json());
          l["rc_datagrams"] = r["rc_datagrams"];
          l["sniffer_kernel_drops"] = r["sniffer_kernel_drops"];
          l["aligned_ticks"] = r["aligned_ticks"];
          l["unaligned_ticks"] = r["unaligned_ticks"];
          l["policy_granted"] = r["policy_granted"];
          l["allocs_per_tick"] = r["allocs_per_tick"];
          if (ff && r["policy_granted"] != "fifo")
            l["note"] = "SCHED_FIFO refused (no CAP_SYS_NICE?): the loop ran SCHED_OTHER";
          copy_costs(r, l);
        }
        l["machine"] = load.end();
        out["latency_us"].push_back(l);
      }
}

void run_floor(const std::vector<int>& sizes, json& out) {
  out["floor_us"] = json::array();
  for (const int n : sizes) {
    const LoadSample load;
    json f = send_floor(n, 300);
    // The FIFO rows' floor: the same batch from a SCHED_FIFO sender (the asio thread's
    // priority in the lab), so a FIFO row is not flattered by a floor the load slowed.
    const json ff = send_floor(n, 300, kFloorFifoPriority);
    if (!ff.contains("error")) {
      f["sendmmsg_fifo_us"] = ff["sendmmsg_us"];
      f["fifo_policy_granted"] = ff["policy"];
    }
    // Beside the bare floors, the same two under a row's own conditions: the sim's receiver in
    // epoll (OTHER, or SCHED_FIFO as the sim is in a FIFO row) and the bench's sniffer on lo.
    const json lo = send_floor(n, 300, 0, {true, 0, true});
    const json lf = send_floor(n, 300, kFloorFifoPriority, {true, kSimFifoPriority, true});
    for (const auto& [key, lab] : {std::pair{"lab", &lo}, std::pair{"lab_fifo", &lf}}) {
      if (lab->contains("error")) {
        f["lab_error"] = (*lab)["error"];
        continue;
      }
      f[std::string("sendmmsg_") + key + "_us"] = (*lab)["sendmmsg_us"];
      f[std::string(key) + "_conditions"] = (*lab)["lab"];
    }
    f["machine"] = load.end();
    out["floor_us"].push_back(f);
  }
  floor_ratios(out);
}

void floor_ratios(json& out) {
  if (!out.contains("floor_us")) return;
  auto p99 = [](const json& f, const char* key) {
    return f.contains(key) ? f[key]["p99"].get<double>() : 0.0;
  };
  for (json& l : out["latency_us"]) {
    for (const json& f : out["floor_us"]) {
      if (f["drones"] != l["drones"] || f.contains("error") || l.contains("error")) continue;
      // A FIFO row against the floor sent at SCHED_FIFO (when it ran), an OTHER row against
      // the SCHED_OTHER floor; each bare and under the row's conditions.
      const bool ff = l["policy"] == "fifo" && f.contains("sendmmsg_fifo_us");
      const double bare = p99(f, ff ? "sendmmsg_fifo_us" : "sendmmsg_us");
      const double lab = p99(f, ff ? "sendmmsg_lab_fifo_us" : "sendmmsg_lab_us");
      const double row = l["p99"].get<double>();
      l["floor_policy"] = ff ? "fifo" : "other";
      l["floor_sendmmsg_p99_us"] = bare;
      l["floor_ratio_p99"] = bare > 0 ? json(r1(row / bare)) : json();
      l["floor_lab_sendmmsg_p99_us"] = lab > 0 ? json(lab) : json();
      l["floor_lab_ratio_p99"] = lab > 0 ? json(r1(row / lab)) : json();
      l["floor_judged"] = lab > 0 ? "lab" : "bare";
    }
  }
}

bool floor_target_size(int drones) noexcept {
  return drones == 200 || drones == 1000;
}

void latency_targets(const RunContext& c, const json& out, std::vector<Target>& targets) {
  if (c.latency_sizes.empty()) return;
  const std::string load = "--load " + std::to_string(c.load_threads);
  for (const json& l : out["latency_us"]) {
    const int nd = l["drones"].get<int>();
    const bool fifo = l["policy"] == "fifo";
    const bool ok = !l.contains("error");
    const bool refused = ok && fifo && l["policy_granted"] != "fifo";
    const std::string tag = std::to_string(nd) + " drones, " + (fifo ? "fifo" : "other") +
                            dds_tag(l.value("dds", false));
    const std::string why = refused ? " (SCHED_FIFO refused)" : "";
    const double p99 = ok ? l["p99"].get<double>() : NAN;
    if (c.load_threads >= 1 && fifo && floor_target_size(nd)) {
      // Judged against the floor measured under the row's own conditions (receiver in epoll,
      // sniffer on lo) when it ran; the bare floor's ratio stays in the entry and the table.
      const bool lab = l.value("floor_judged", std::string()) == "lab";
      const char* key = lab ? "floor_lab_ratio_p99" : "floor_ratio_p99";
      const double ratio = ok && l.contains(key) && l[key].is_number() ? l[key].get<double>() : NAN;
      const std::string floor = lab ? "floor p99 (receiver in epoll + sniffer)" : "bare floor p99";
      targets.push_back({"mocap->rc p99 / " + floor + ", " + tag + ", " + load + why, ratio, "<= 2",
                         !refused && ratio <= 2.0});
    }
    if (c.load_threads >= 1 && !fifo && nd == 3)
      targets.push_back(
          {"mocap->rc latency p99, " + tag + ", " + load + " (us)", p99, "<= 1000", p99 <= 1000});
    if (c.load_threads == 0 && nd == 200)
      targets.push_back({"mocap->rc latency p99, " + tag + ", idle (--load 0) (us)" + why, p99,
                         "<= 1000", !refused && p99 <= 1000});
  }
}

void run_loop(const RunContext& ctx, json& out, std::vector<Target>& targets) {
  // SCHED_OTHER first: a SCHED_FIFO child mlockall()s only itself, but keep the order plain.
  for (bool ff : {false, true})
    for (double hz : ctx.loop_rates)
      for (bool dds : ctx.dds_modes) {
        const LoadSample load;
        // cyclictest inside the loop child's window, in alternating slices (interleave.hpp): the
        // two samples see the same machine, not two conditions seconds apart.
        ChildArgs a = child_args(ctx, 3, hz, ff, false, false, dds);
        a.cyclictest_slice_s = kCyclictestSliceS;
        if (ctx.loop_seconds > 0) a.seconds = ctx.loop_seconds;
        const json r = run_child_process(ctx.self, a);
        const json c = r.contains("cyclictest_us") ? r["cyclictest_us"]
                                                   : json{{"error", "the loop child ran none"}};
        json e;
        e["machine"] = load.end();  // around both: the loop's run and cyclictest's
        e["method"] =
            "interleaved: one loop child flies for 2 x --seconds; the window alternates "
            "--seconds of loop slices and of cyclictest runs (-l rate x slice_s samples each, "
            "the loop's rate, policy and nice), loop first; lateness_us pools the loop's ticks "
            "outside cyclictest's runs (fork to exit), cyclictest_us the runs' summed histograms; "
            "lateness_beside_cyclictest_us: the loop's ticks during the runs (not judged); "
            "verdict: each p99's distribution-free order-statistic interval at 97.5 % "
            "(lateness_p99_interval_us, cyclictest_us.p99_interval_us), the ratio's interval "
            "from them (both hold at >= 95 %): PASS when its top <= 1.5, FAIL when its bottom "
            "> 1.5, UNDECIDED when it spans 1.5 or a bound is open (too few ticks: "
            "--loop-seconds)";
        e["slice_s"] = kCyclictestSliceS;
        if (r.contains("lateness_beside_cyclictest_us"))
          e["lateness_beside_cyclictest_us"] = r["lateness_beside_cyclictest_us"];
        e["rate_hz"] = hz;
        e["policy"] = ff ? "fifo" : "other";
        e["dds"] = dds;
        e["cyclictest_us"] = c;
        e["nice"] = ff ? 0 : ctx.nice;  // the loop's and cyclictest's (SCHED_OTHER rows only)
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
          e["allocs"] = r["allocs"];
          e["allocs_per_tick"] = r["allocs_per_tick"];
          if (r.contains("dds_bridge")) e["dds_bridge"] = r["dds_bridge"];
          const double lp99 = r["lateness_us"]["p99"].get<double>();
          const double mean = r["lateness_us"]["mean"].get<double>();
          const bool cok = !c.contains("error");
          const Verdict v = judge_lateness(lp99, cok ? c["p99"].get<double>() : NAN);
          e["ratio_p99"] = std::isfinite(v.ratio) ? json(r1(100 * v.ratio) / 100) : json(nullptr);
          e["seconds"] = a.seconds;
          if (r.contains("lateness_p99_interval_us"))
            e["lateness_p99_interval_us"] = r["lateness_p99_interval_us"];
          const std::string tag = std::to_string(static_cast<int>(hz)) + " Hz " +
                                  (ff ? "fifo" : "other") + dds_tag(dds);
          // The verdict from the ratio's interval (quantile_ci.hpp): PASS / FAIL only when the
          // interval is on one side of 1.5, UNDECIDED when it spans it (too few ticks); the
          // point ratio stays the target's value.
          std::string verdict = "UNDECIDED";
          if (r.contains("ratio_p99_interval")) {
            e["ratio_p99_interval"] = r["ratio_p99_interval"];
            verdict = r["ratio_p99_interval"]["verdict"].get<std::string>();
          }
          e["verdict"] = verdict;
          targets.push_back({"lateness p99 / cyclictest p99, " + tag, v.ratio,
                             "<= 1.5, 95 % interval", verdict == "PASS", verdict});
          const double pct = 100.0 * mean / (1e6 / hz);
          targets.push_back(
              {"mean lateness % of period, " + tag, r1(pct * 100) / 100, "< 3", pct < 3.0});
          targets.push_back({"loop allocations per tick, " + tag,
                             r["allocs_per_tick"].get<double>(), "== 0",
                             r["allocs"].get<long>() == 0});
          if (ff && r["policy_granted"] != "fifo")
            e["note"] = "SCHED_FIFO refused: the loop ran SCHED_OTHER";
        }
        out["loop"].push_back(e);
      }
}

}  // namespace skein::bench
