// skein-bench: how fast and how tight the daemon is (issue 7). One run measures
//   loop     the real ControlLoop (3 simulated drones flying) at 50/100/500 Hz, SCHED_OTHER and
//            SCHED_FIFO: wake-up lateness p50/p99/max and overruns, beside cyclictest run with
//            the same period and policy (the machine's floor);
//   latency  from a mocap datagram on the wire to the rc datagram it caused on the wire, and the
//            age of the pose when the control law used it (3 drones and the largest fleet);
//   scale    1..N drones at 50 Hz: compute per tick, CPU %, RSS, heap allocations per tick on the
//            loop's thread (counting allocator), page faults of the loop's thread;
//   parse    NatNet frame decode per rigid body, VRPN message decode, Tello state decode;
//   floor    the same rc batches as the latency section sent on loopback with no daemon (one
//            sendto each, and one sendmmsg): the machine's own cost, beside each latency row.
// Every fleet measurement runs in its own child process (`skein-bench --child ...`): the real
// daemon parts built by daemon::FlightStack as skeind builds them, against a real skein-sim
// process on loopback (own ports). Nothing here runs in the control loop; the loop is the
// daemon's own code. This main parses the command line and runs the sections (src/bench/).
#include <spdlog/spdlog.h>
#include <algorithm>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

// The counting allocator's operators: in this file only (the fleet run counts the loop's thread).
#include "skein/bench/alloc_counter.hpp"
#include "skein/bench/fleet_run.hpp"
#include "skein/bench/parse_costs.hpp"
#include "skein/bench/proc_stats.hpp"
#include "skein/bench/report.hpp"
#include "skein/bench/sections.hpp"
#include "skein/bench/send_floor.hpp"
#include "skein/bench/stats.hpp"
#include "skein/core/limits.hpp"

using nlohmann::json;
namespace fs = std::filesystem;
namespace bench = skein::bench;

namespace {

struct Cli {
  bool quick = false, child = false, fifo = false, sniff = false, align = false;
  double seconds = 0, rate = 50;
  int drones = 3;
  std::string json_path, only = "parse,scale,latency,loop,floor", sim;
  std::vector<int> fleet_sizes = {1, 3, 10, 50, 64, 200};
  std::vector<int> latency_sizes = {3, 64, 200};
};

void add_options(CLI::App& app, Cli& o) {
  app.add_flag("--quick", o.quick, "3 s samples (CI smoke run)");
  app.add_option("--seconds", o.seconds, "sample length per measurement (default 10, quick 3)")
      ->check(CLI::Range(1.0, 600.0));
  app.add_option("--json", o.json_path, "write the results as JSON to this file ('-': stdout)");
  app.add_option("--only", o.only, "sections to run: parse,scale,latency,loop,floor");
  app.add_option("--sim", o.sim, "skein-sim binary (default: next to skein-bench)");
  app.add_option("--fleet-sizes", o.fleet_sizes, "drone counts of the scale section")
      ->delimiter(',')
      ->check(CLI::Range(1, static_cast<int>(skein::core::kMaxDrones)));
  app.add_option("--latency-sizes", o.latency_sizes,
                 "drone counts of the latency section, smallest first (default 3,64,200)")
      ->delimiter(',')
      ->check(CLI::Range(1, static_cast<int>(skein::core::kMaxDrones)));
  auto* ch = app.add_flag("--child", o.child, "internal: one fleet run, JSON line on stdout");
  ch->group("");
  app.add_option("--drones", o.drones, "internal (--child)")
      ->group("")
      ->check(CLI::Range(1, static_cast<int>(skein::core::kMaxDrones)));
  app.add_option("--rate", o.rate, "internal (--child)")->group("")->check(CLI::Range(1.0, 1000.0));
  app.add_flag("--fifo", o.fifo, "internal (--child)")->group("");
  app.add_flag("--sniff", o.sniff, "internal (--child)")->group("");
  app.add_flag("--align", o.align, "internal (--child): loop.align_to_mocap")->group("");
}

/// Every section asked for, in order, into one JSON document and its targets.
json run_sections(const Cli& o, const bench::RunContext& ctx, std::vector<bench::Target>& targets) {
  auto want = [&](const char* s) { return o.only.find(s) != std::string::npos; };
  json out;
  out["quick"] = o.quick;
  out["seconds_per_sample"] = o.seconds;
  out["loadavg_at_start"] = bench::loadavg();
  out["cpus"] = std::thread::hardware_concurrency();
  out["loop"] = json::array();
  out["latency_us"] = json::array();
  out["scale"] = json::array();
  const auto jiffies0 = bench::cpu_jiffies();
  if (want("parse")) {
    std::fprintf(stderr, "skein-bench: parse costs ...\n");
    out["parse_ns"] = bench::parse_costs();
  }
  if (want("scale")) bench::run_scale(ctx, o.fleet_sizes, out, targets);
  bench::per_drone_targets(out, targets);
  if (want("latency")) bench::run_latency(ctx, out, targets);
  if (want("loop")) bench::run_loop(ctx, out, targets);
  if (want("floor")) {
    std::fprintf(stderr, "skein-bench: send floor ...\n");
    out["floor_us"] = json::array();
    for (const int n : o.latency_sizes) out["floor_us"].push_back(bench::send_floor(n, 300));
    bench::floor_ratios(out);
  }
  // How loaded the machine was: every figure above shares the CPUs with it.
  const auto j1 = bench::cpu_jiffies();
  const double dt = j1.first - jiffies0.first;
  out["loadavg_at_end"] = bench::loadavg();
  out["steal_pct"] = dt > 0 ? bench::r1(100.0 * (j1.second - jiffies0.second) / dt) : 0.0;
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"skein-bench: loop timing, latency, scale and parse costs of the Skein daemon"};
  Cli o;
  add_options(app, o);
  CLI11_PARSE(app, argc, argv);

  if (o.seconds <= 0) o.seconds = o.quick ? 3 : 10;
  std::sort(o.latency_sizes.begin(), o.latency_sizes.end());  // the targets take the ends
  std::string self = fs::read_symlink("/proc/self/exe").string();
  if (o.sim.empty()) o.sim = (fs::path(self).parent_path() / "skein-sim").string();
  if (!fs::exists(o.sim)) {
    std::fprintf(stderr, "skein-bench: skein-sim not found at %s (use --sim)\n", o.sim.c_str());
    return 2;
  }

  if (o.child) {
    spdlog::set_level(spdlog::level::warn);
    bench::ChildArgs a{o.drones, o.rate, o.fifo, o.seconds, o.sniff, o.sim, o.align};
    std::printf("\n%s\n", bench::child_run(a).dump().c_str());
    return 0;
  }

  std::vector<bench::Target> targets;
  json out = run_sections(o, {self, o.sim, o.seconds, o.latency_sizes}, targets);
  const std::string table = bench::report(out, targets);
  (o.json_path == "-" ? std::cerr : std::cout) << table;
  if (o.json_path.empty()) return 0;
  if (o.json_path == "-") {
    std::cout << out.dump(2) << "\n";
  } else {
    std::ofstream f(o.json_path);
    f << out.dump(2) << "\n";
    if (!f) {
      std::fprintf(stderr, "skein-bench: cannot write %s\n", o.json_path.c_str());
      return 2;
    }
  }
  return 0;
}
