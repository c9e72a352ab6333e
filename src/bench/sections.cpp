#include "skein/bench/sections.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "skein/bench/cyclictest.hpp"
#include "skein/bench/fleet_run.hpp"
#include "skein/bench/stats.hpp"

namespace skein::bench {

using nlohmann::json;

namespace {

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
    targets.push_back({"allocations per tick, " + std::to_string(nd) + " drones",
                       r["allocs_per_tick"].get<double>(), "== 0", r["allocs"].get<long>() == 0});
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
  return s;
}

}  // namespace

void run_scale(const RunContext& c, const std::vector<int>& fleet_sizes, json& out,
               std::vector<Target>& targets) {
  for (int nd : fleet_sizes) {
    const json r = run_child_process(c.self, {nd, 50, false, c.seconds, false, c.sim});
    out["scale"].push_back(scale_entry(nd, r, targets));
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

void run_latency(const RunContext& c, json& out, std::vector<Target>& targets) {
  for (int nd : c.latency_sizes) {
    const json r = run_child_process(c.self, {nd, 50, false, c.seconds, true, c.sim, true});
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
    if (nd == c.latency_sizes.front() || nd == c.latency_sizes.back()) {  // the smallest, largest
      const bool ok = !l.contains("error");
      targets.push_back({"mocap->rc latency p99, " + std::to_string(nd) + " drones (us)",
                         ok ? l["p99"].get<double>() : NAN,
                         "< " + std::to_string(static_cast<int>(limit)),
                         ok && l["p99"].get<double>() < limit});
    }
    out["latency_us"].push_back(l);
  }
}

void floor_ratios(json& out) {
  if (!out.contains("floor_us")) return;
  for (json& l : out["latency_us"]) {
    for (const json& f : out["floor_us"]) {
      if (f["drones"] != l["drones"] || f.contains("error") || l.contains("error")) continue;
      const double floor_p99 = f["sendmmsg_us"]["p99"].get<double>();
      l["floor_sendmmsg_p99_us"] = floor_p99;
      l["floor_ratio_p99"] = floor_p99 > 0 ? json(r1(l["p99"].get<double>() / floor_p99)) : json();
    }
  }
}

void run_loop(const RunContext& ctx, json& out, std::vector<Target>& targets) {
  // SCHED_OTHER first: a SCHED_FIFO child mlockall()s only itself, but keep the order plain.
  for (bool ff : {false, true})
    for (double hz : {50.0, 100.0, 500.0}) {
      const json r = run_child_process(ctx.self, {3, hz, ff, ctx.seconds, false, ctx.sim});
      std::fprintf(stderr, "skein-bench: cyclictest %g Hz %s ...\n", hz, ff ? "fifo" : "other");
      const json c = cyclictest(hz, ff, ctx.seconds);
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

}  // namespace skein::bench
