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

/// The 1-minute load average of a "1.23 0.98 0.77" text.
std::string load1(const json& v) {
  if (!v.is_string()) return "?";
  const std::string s = v.get<std::string>();
  return s.substr(0, s.find(' '));
}

/// "load 1.23->1.50 steal 0.0%": the machine's load around an entry's measurement.
std::string machine_text(const json& e) {
  if (!e.contains("machine")) return "";
  const json& m = e["machine"];
  char b[96];
  std::snprintf(b, sizeof b, "load %s->%s steal %.1f%%", load1(m["loadavg_start"]).c_str(),
                load1(m["loadavg_end"]).c_str(), num(m["steal_pct"]));
  return b;
}

/// The daemon's threads in the order of the data flow (others, if any, after them).
const char* const kThreadOrder[] = {"skein-mocap", "skein-loop", "skein-io",    "skein-log",
                                    "skein-dds",   "skein-plan", "skein-ident", "skein-ctl"};

/// One entry's thread costs: "mocap 1.2us 0.6% | loop ... || sim 12.0%"; with --pin, each
/// thread's allowed CPUs too ("loop@1").
std::string threads_text(const json& e) {
  std::string t;
  char b[128];
  const bool pinned = e.value("loop_cpu_pinned", -1) >= 0 || e.value("io_cpu_pinned", -1) >= 0;
  if (e.contains("threads") && e["threads"].is_object()) {
    const json& th = e["threads"];
    auto add = [&](const std::string& name, const json& v) {
      const std::string at = pinned ? "@" + v.value("cpus", std::string("?")) : "";
      const std::string pol = v.value("policy", std::string("other"));
      const std::string rt = pol.rfind("fifo ", 0) == 0         ? "/f" + pol.substr(5)
                             : pol.rfind("other nice ", 0) == 0 ? "/n" + pol.substr(11)
                                                                : "";
      std::snprintf(b, sizeof b, "%s%s%s%s %.1fus %.1f%%", t.empty() ? "" : " | ",
                    name.substr(name.rfind('-') + 1).c_str(), rt.c_str(), at.c_str(),
                    num(v["us_per_tick"]), num(v["cpu_pct"]));
      t += b;
    };
    for (const char* name : kThreadOrder)
      if (th.contains(name)) add(name, th[name]);
    for (const auto& [name, v] : th.items()) {
      bool known = false;
      for (const char* k : kThreadOrder) known = known || name == k;
      if (!known) add(name, v);
    }
  }
  if (e.contains("sim_cpu_pct")) {
    std::snprintf(b, sizeof b, " || sim%s %.1f%%",
                  e.value("sim_policy", std::string()) == "fifo" ? "/fifo" : "",
                  num(e["sim_cpu_pct"]));
    t += b;
    if (e.contains("sim_on_time") && e["sim_on_time"].is_object()) {
      const json& o = e["sim_on_time"];
      std::snprintf(
          b, sizeof b, " (late: physics %llu of %llu, mocap %llu of %llu)",
          o["physics_late"].get<unsigned long long>(), o["physics_ticks"].get<unsigned long long>(),
          o["mocap_late"].get<unsigned long long>(), o["mocap_frames"].get<unsigned long long>());
      t += b;
    }
  }
  return t;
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
         "faults  sim cpu %  machine\n";
    for (const auto& s : out["scale"]) {
      if (s.contains("error")) {
        t << "               " << s["drones"]
          << "  not run: " << first_line(s["error"].get<std::string>()) << "\n";
        continue;
      }
      std::snprintf(line, sizeof line,
                    "               %6d  %12.1f / %7.1f  %5.1f  %6.1f  %11.2f  %11ld  %9.1f  %s\n",
                    s["drones"].get<int>(), num(s["tick_compute_us"]),
                    num(s["tick_compute_p50_us"]), num(s["cpu_pct"]), num(s["rss_mb"]),
                    num(s["allocs_per_tick"]), s["loop_page_faults"].get<long>(),
                    num(s.value("sim_cpu_pct", json())), machine_text(s).c_str());
      t << line;
    }
  }
}

void latency_table(const json& out, std::ostringstream& t) {
  char line[256];
  if (!out["latency_us"].empty()) {
    t << "\nlatency (50 Hz, mocap 120 Hz, loop.align_to_mocap on)\n"
         "  drones  policy  dds  frame->rc p50/p99/max us     pose age p99 us  wake->rc p99 us  "
         "p99/floor bare/lab (a target only fifo at 200 and 1000 drones: lab)  allocs/tick  "
         "machine\n";
    for (const auto& l : out["latency_us"]) {
      const std::string policy = l.value("policy", std::string("other"));
      if (l.contains("error")) {
        t << "  " << l["drones"] << "  " << policy << (l.value("dds", false) ? " dds" : "")
          << "  not run: " << first_line(l["error"].get<std::string>()) << "  " << machine_text(l)
          << "\n";
        continue;
      }
      std::snprintf(line, sizeof line,
                    "  %6d  %-6s  %-3s  %7.0f / %7.0f / %7.0f    %15.0f  %15.1f  %5.1f / %5.1f  "
                    "%11.3f  %s%s\n",
                    l["drones"].get<int>(), policy.c_str(), l.value("dds", false) ? "on" : "off",
                    num(l["p50"]), num(l["p99"]), num(l["max"]), num(l["pose_age_p99_us"]),
                    num(l["wake_to_rc_us"]["p99"]), num(l.value("floor_ratio_p99", json())),
                    num(l.value("floor_lab_ratio_p99", json())),
                    num(l.value("allocs_per_tick", json())), machine_text(l).c_str(),
                    l.contains("note") ? "  (SCHED_FIFO refused: ran OTHER)" : "");
      t << line;
      if (l.contains("stages_us") && l["stages_us"].is_object()) {
        const json& g = l["stages_us"];
        auto p = [&](const char* k) {
          return g.contains(k) && g[k].is_object() ? num(g[k]["p99"]) : NAN;
        };
        std::snprintf(line, sizeof line,
                      "          stages p99 us: frame->rx %.0f  rx->wake %.0f  wake->first rc "
                      "%.0f  first->last rc %.0f\n",
                      p("frame_to_rx"), p("rx_to_wake"), p("wake_to_first_rc"),
                      p("first_to_last_rc"));
        t << line;
      }
      if (l.contains("stale_ticks") && l["stale_ticks"].is_object()) {
        const json& s = l["stale_ticks"];
        std::snprintf(line, sizeof line,
                      "          stale ticks (pose > half a frame old) %ld: frame just after the "
                      "wake %ld, no frame for 1.5 frames %ld, other %ld\n",
                      s.value("n", 0L), s.value("frame_just_after", 0L), s.value("no_frame", 0L),
                      s.value("other", 0L));
        t << line;
      }
    }
  }
}

/// The remote section (issue 15): daemon A's leader sample -> daemon B's rc on the wire.
void remote_table(const json& out, std::ostringstream& t) {
  if (!out.contains("remote_leader")) return;
  const json& r = out["remote_leader"];
  t << "\nremote leader (leader's capture stamp at daemon A -> rc of daemon B's drones on lo, "
       "one CLOCK_MONOTONIC)\n";
  if (r.contains("error")) {
    t << "  not run: " << first_line(r["error"].get<std::string>()) << "\n";
    return;
  }
  char line[256];
  const json& c = r["capture_to_b_rc_us"];
  const json& f = r["frame_wire_to_b_rc_us"];
  std::snprintf(line, sizeof line,
                "  capture -> B rc p50/p99/max us %.1f / %.1f / %.1f   frame on lo -> B rc "
                "%.1f / %.1f / %.1f   %s\n",
                num(c["p50"]), num(c["p99"]), num(c["max"]), num(f["p50"]), num(f["p99"]),
                num(f["max"]), machine_text(r).c_str());
  t << line;
}

void floor_table(const json& out, std::ostringstream& t) {
  char line[512];
  if (!out.contains("floor_us") || out["floor_us"].empty()) return;
  t << "\nfloor (the same rc batch on loopback, no daemon): bare, and under a latency row's "
       "conditions (the FIFO targets, at 200 and 1000 drones only, are judged against the "
       "latter)\n"
       "  drones  sendto each min/mean/p99 us     one sendmmsg min/mean/p99 us  sendmmsg at FIFO "
       "min/mean/p99 us  latency p99 / floor other/fifo  machine\n";
  for (const auto& f : out["floor_us"]) {
    if (f.contains("error")) {
      t << "  " << f["drones"] << "  not run: " << first_line(f["error"].get<std::string>())
        << "\n";
      continue;
    }
    double other = NAN, fifo = NAN;
    for (const auto& l : out["latency_us"])
      if (l["drones"] == f["drones"] && l.contains("floor_ratio_p99"))
        (l.value("policy", std::string("other")) == "fifo" ? fifo : other) =
            num(l["floor_ratio_p99"]);
    const json &a = f["sendto_us"], &b = f["sendmmsg_us"];
    const json c = f.value("sendmmsg_fifo_us", json::object());
    const json lo = f.value("sendmmsg_lab_us", json::object());
    const json lf = f.value("sendmmsg_lab_fifo_us", json::object());
    std::snprintf(line, sizeof line,
                  "  %6d  %7.1f / %7.1f / %7.1f       %7.1f / %7.1f / %7.1f       %7.1f / %7.1f / "
                  "%7.1f          %6.1f / %6.1f  %s\n",
                  f["drones"].get<int>(), num(a["min"]), num(a["mean"]), num(a["p99"]),
                  num(b["min"]), num(b["mean"]), num(b["p99"]), num(c.value("min", json())),
                  num(c.value("mean", json())), num(c.value("p99", json())), other, fifo,
                  machine_text(f).c_str());
    t << line;
    double lother = NAN, lfifo = NAN;
    for (const auto& l : out["latency_us"])
      if (l["drones"] == f["drones"] && l.contains("floor_lab_ratio_p99"))
        (l.value("policy", std::string("other")) == "fifo" ? lfifo : lother) =
            num(l["floor_lab_ratio_p99"]);
    std::snprintf(line, sizeof line,
                  "          with a row's conditions (sim receiver in epoll, sniffer on lo): "
                  "sendmmsg min/mean/p99 us other %.1f / %.1f / %.1f, fifo %.1f / %.1f / %.1f;"
                  "  latency p99 / this floor other/fifo %.1f / %.1f%s\n",
                  num(lo.value("min", json())), num(lo.value("mean", json())),
                  num(lo.value("p99", json())), num(lf.value("min", json())),
                  num(lf.value("mean", json())), num(lf.value("p99", json())), lother, lfifo,
                  f.contains("lab_error") ? "  (not run: see lab_error)" : "");
    t << line;
  }
}

void loop_table(const json& out, std::ostringstream& t) {
  char line[256];
  if (!out["loop"].empty()) {
    t << "\nloop (3 drones)  Hz  policy  dds  lateness p50/p99/max us   cyclictest p50/p99/max "
         "us  ratio  overruns  allocs/tick  machine\n";
    for (const auto& e : out["loop"]) {
      const json& c = e["cyclictest_us"];
      if (e.contains("error")) {
        t << "  " << e["rate_hz"] << " " << e["policy"] << (e.value("dds", false) ? " dds" : "")
          << " not run: " << first_line(e["error"].get<std::string>()) << "\n";
        continue;
      }
      std::snprintf(line, sizeof line,
                    "            %6.0f  %-6s  %-3s  %6.1f / %6.1f / %7.1f   %6.0f / %6.0f / %7.0f "
                    "  %5.2f  %8ld  %11.3f  %s%s\n",
                    e["rate_hz"].get<double>(), e["policy"].get<std::string>().c_str(),
                    e.value("dds", false) ? "on" : "off", num(e["lateness_us"]["p50"]),
                    num(e["lateness_us"]["p99"]), num(e["lateness_us"]["max"]),
                    num(c.value("p50", json())), num(c.value("p99", json())),
                    num(c.value("max", json())), num(e["ratio_p99"]), e["overruns"].get<long>(),
                    num(e.value("allocs_per_tick", json())), machine_text(e).c_str(),
                    e.contains("note") ? "  (fifo refused)" : "");
      t << line;
      if (e.contains("ratio_p99_interval")) {  // the intervals behind the verdict
        const json& ri = e["ratio_p99_interval"];
        const json& li = e["lateness_p99_interval_us"];
        const json& ci = c["p99_interval_us"];
        auto fixed = [](double v, int digits) {
          char b[32];
          std::snprintf(b, sizeof b, "%.*f", digits, v);
          return std::string(b);
        };
        auto side = [&](const json& q, const char* k, const char* open) {
          return q[std::string(k) + "_bounded"].get<bool>() ? fixed(q[k].get<double>(), 1)
                                                            : std::string(open);
        };
        std::snprintf(line, sizeof line,
                      "              p99 97.5 %% intervals: loop %s..%s us (%ld ticks), cyclictest "
                      "%s..%s us (%ld); ratio %.2f..%s at 95 %%: %s\n",
                      side(li, "lower", "open").c_str(), side(li, "upper", "open").c_str(),
                      li["n"].get<long>(), side(ci, "lower", "open").c_str(),
                      side(ci, "upper", "open").c_str(), ci["n"].get<long>(),
                      ri["lower"].get<double>(),
                      ri["upper"].is_null() ? "open" : fixed(ri["upper"].get<double>(), 2).c_str(),
                      ri["verdict"].get<std::string>().c_str());
        t << line;
      }
    }
  }
}

void threads_table(const json& out, std::ostringstream& t) {
  bool any = false;
  auto rows = [&](const char* section, const json& entries) {
    for (const auto& e : entries) {
      if (e.contains("error") || !e.contains("threads")) continue;
      if (!any) t << "\nthreads (CPU us per tick, % of one core; the sim is its own process)\n";
      any = true;
      t << "  " << section << " " << e["drones"] << " " << e.value("policy", std::string("other"))
        << ": " << threads_text(e) << "\n";
    }
  };
  rows("scale", out["scale"]);
  rows("latency", out["latency_us"]);
}

}  // namespace

std::string report(json& out, const std::vector<Target>& targets) {
  std::ostringstream t;
  char line[256];
  parse_table(out, t);
  scale_table(out, t);
  latency_table(out, t);
  floor_table(out, t);
  remote_table(out, t);
  loop_table(out, t);
  threads_table(out, t);
  t << "\nmachine: " << out["cpus"] << " CPUs, --load " << out.value("load_threads", 0)
    << " (busy threads of the bench's own), load average at start "
    << first_line(out["loadavg_at_start"].get<std::string>()) << ", at end "
    << first_line(out["loadavg_at_end"].get<std::string>()) << ", hypervisor steal "
    << out["steal_pct"] << " % of CPU time during the run\n";
  t << "\ntargets\n";
  json tj = json::array();
  for (const auto& g : targets) {
    const std::string word = !g.verdict.empty() ? g.verdict : g.pass ? "PASS" : "FAIL";
    std::snprintf(line, sizeof line, "  %-9s %-58s %10.3g  (%s)\n", word.c_str(), g.name.c_str(),
                  g.value, g.limit.c_str());
    t << line;
    tj.push_back({{"name", g.name},
                  {"value", std::isnan(g.value) ? json(nullptr) : json(g.value)},
                  {"limit", g.limit},
                  {"pass", g.pass},
                  {"verdict", word}});
  }
  out["targets"] = tj;
  return t.str();
}

}  // namespace skein::bench
