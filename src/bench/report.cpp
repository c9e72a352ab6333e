#include "skein/bench/report.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "skein/bench/stats.hpp"

namespace skein::bench {

using nlohmann::json;

namespace {

double num(const json& v) {
  return v.is_number() ? v.get<double>() : NAN;
}

void parse_table(const json& out, std::ostringstream& t) {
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
}

void scale_table(const json& out, std::ostringstream& t) {
  char line[256];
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
}

void latency_table(const json& out, std::ostringstream& t) {
  char line[256];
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
}

void floor_table(const json& out, std::ostringstream& t) {
  char line[256];
  if (!out.contains("floor_us") || out["floor_us"].empty()) return;
  t << "\nfloor (the same rc batch on loopback, no daemon)\n"
       "  drones  sendto each min/mean/p99 us     one sendmmsg min/mean/p99 us  latency p99 / "
       "floor\n";
  for (const auto& f : out["floor_us"]) {
    if (f.contains("error")) {
      t << "  " << f["drones"] << "  not run: " << first_line(f["error"].get<std::string>())
        << "\n";
      continue;
    }
    double ratio = NAN;
    for (const auto& l : out["latency_us"])
      if (l["drones"] == f["drones"] && l.contains("floor_ratio_p99"))
        ratio = num(l["floor_ratio_p99"]);
    const json &a = f["sendto_us"], &b = f["sendmmsg_us"];
    std::snprintf(line, sizeof line,
                  "  %6d  %7.1f / %7.1f / %7.1f       %7.1f / %7.1f / %7.1f       %8.1f\n",
                  f["drones"].get<int>(), num(a["min"]), num(a["mean"]), num(a["p99"]),
                  num(b["min"]), num(b["mean"]), num(b["p99"]), ratio);
    t << line;
  }
}

void loop_table(const json& out, std::ostringstream& t) {
  char line[256];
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
}

}  // namespace

std::string report(json& out, const std::vector<Target>& targets) {
  std::ostringstream t;
  char line[256];
  parse_table(out, t);
  scale_table(out, t);
  latency_table(out, t);
  floor_table(out, t);
  loop_table(out, t);
  t << "\nmachine: " << out["cpus"] << " CPUs, load average at start "
    << first_line(out["loadavg_at_start"].get<std::string>()) << ", at end "
    << first_line(out["loadavg_at_end"].get<std::string>()) << ", hypervisor steal "
    << out["steal_pct"] << " % of CPU time during the run\n";
  t << "\ntargets\n";
  json tj = json::array();
  for (const auto& g : targets) {
    std::snprintf(line, sizeof line, "  %-4s %-58s %10.3g  (%s)\n", g.pass ? "PASS" : "FAIL",
                  g.name.c_str(), g.value, g.limit.c_str());
    t << line;
    tj.push_back({{"name", g.name},
                  {"value", std::isnan(g.value) ? json(nullptr) : json(g.value)},
                  {"limit", g.limit},
                  {"pass", g.pass}});
  }
  out["targets"] = tj;
  return t.str();
}

}  // namespace skein::bench
