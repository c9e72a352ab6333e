// skein-bench: how fast and how tight the daemon is (issue 7). One run measures
//   loop     the real ControlLoop (3 simulated drones flying) at 50/100/500 Hz, SCHED_OTHER and
//            SCHED_FIFO: wake-up lateness p50/p99/max and overruns, beside cyclictest run with
//            the same period and policy (the machine's floor) in alternating 1 s slices of the
//            same window (bench/interleave.hpp), each side's samples pooled;
//   latency  from a mocap datagram on the wire to the rc datagram it caused on the wire, and the
//            age of the pose when the control law used it, each fleet size under SCHED_OTHER
//            and SCHED_FIFO;
//   scale    1..N drones at 50 Hz: compute per tick, CPU %, RSS, heap allocations per tick on the
//            loop's thread (counting allocator), page faults of the loop's thread;
//   parse    NatNet frame decode per rigid body, VRPN message decode, Tello state decode;
//   remote   (built with Cyclone DDS) two daemons on DDS, B's drones following A's leader: the
//            leader's mocap sample at A -> the rc datagram of B's drones that flew by it;
//   floor    the same rc batches as the latency section sent on loopback with no daemon (one
//            sendto each, and one sendmmsg): the machine's own cost, beside each latency row;
//            bare, and with a row's conditions (the sim's receiver in epoll, the sniffer).
// Each fleet run reports every daemon thread's CPU per tick and the sim's CPU apart; each row the
// machine's load around it. --load N adds N busy threads of the bench's own for the whole run;
// --pin loop=C,io=C pins the loop's and the asio thread of every fleet run (loop.cpu, io.cpu).
// --dds off|on|both runs the loop and latency sections without the DDS bridge, with it (a dds:
// section, loopback only, domain kBenchDdsDomain: issue 15's "the loop's figures must not
// change"), or both, each off row beside its on row.
// Every fleet measurement runs in its own child process (`skein-bench --child ...`): the real
// daemon parts built by daemon::FlightStack as skeind builds them, against a real skein-sim
// process on loopback (own ports). Nothing here runs in the control loop; the loop is the
// daemon's own code. This main parses the command line and runs the sections (src/bench/).
#include <spdlog/spdlog.h>
#include <algorithm>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

// The counting allocator's operators: in this file only (the fleet run counts the loop's thread).
#include "skein/bench/alloc_counter.hpp"
#include "skein/bench/busy_load.hpp"
#include "skein/bench/fleet_run.hpp"
#include "skein/bench/lab.hpp"
#include "skein/bench/parse_costs.hpp"
#include "skein/bench/proc_stats.hpp"
#include "skein/bench/remote_run.hpp"
#include "skein/bench/report.hpp"
#include "skein/bench/sections.hpp"
#include "skein/bench/send_floor.hpp"
#include "skein/bench/stats.hpp"
#include "skein/config/loader.hpp"
#include "skein/core/limits.hpp"

using nlohmann::json;
namespace fs = std::filesystem;
namespace bench = skein::bench;

namespace {

struct Cli {
  bool quick = false, child = false, child_remote = false, fifo = false, sniff = false,
       align = false, dds_child = false;
  double seconds = 0, loop_seconds = 0, rate = 50, cyclictest_slice_s = 0;
  int drones = 3, load = 0, loop_cpu = -1, io_cpu = -1, nice = 0, frame_spin_us = -1, rc_chunk = -1;
  std::string json_path, only = "parse,scale,latency,loop,floor,remote", sim, pin, dds = "off";
  std::vector<int> fleet_sizes = {1, 3, 10, 50, 64, 200};
  std::vector<int> latency_sizes = {3, 64, 200};
  std::vector<double> loop_rates = {50, 100, 500};
};

void add_options(CLI::App& app, Cli& o) {
  app.add_flag("--quick", o.quick, "3 s samples (CI smoke run)");
  app.add_option("--seconds", o.seconds, "sample length per measurement (default 10, quick 3)")
      ->check(CLI::Range(1.0, 600.0));
  app.add_option("--loop-seconds", o.loop_seconds,
                 "the loop section's sample per row (its child flies twice that: loop and "
                 "cyclictest slices), so the p99s' intervals close (default 20, quick: --seconds)")
      ->check(CLI::Range(1.0, 600.0));
  app.add_option("--json", o.json_path, "write the results as JSON to this file ('-': stdout)");
  app.add_option("--only", o.only, "sections to run: parse,scale,latency,loop,floor,remote");
  app.add_option("--sim", o.sim, "skein-sim binary (default: next to skein-bench)");
  app.add_option("--load", o.load,
                 "N busy threads of the bench's own (spinning, SCHED_OTHER) for the whole run, so "
                 "a loaded run can be repeated (default 0)")
      ->check(CLI::Range(0, 64));
  app.add_option("--pin", o.pin,
                 "pin the daemon's threads in every fleet run: loop=CPU,io=CPU (loop.cpu, "
                 "io.cpu; -1 or left out: not pinned)");
  app.add_option("--nice", o.nice,
                 "loop.nice of every fleet run: the mocap receiver's, loop's and io thread's nice "
                 "under SCHED_OTHER (negative needs root / CAP_SYS_NICE); the loop section's "
                 "OTHER cyclictest runs at the same nice (default 0)")
      ->check(CLI::Range(-20, 19));
  app.add_option("--frame-spin-us", o.frame_spin_us,
                 "loop.frame_spin_us of every fleet run: the aligned loop spins +-N us around "
                 "the expected mocap frame (0: sleep only; default: the config's, 0)")
      ->check(CLI::Range(-1, 2000));
  app.add_option("--rc-chunk", o.rc_chunk,
                 "loop.rc_chunk of every fleet run: the loop hands each N drones' rc to the io "
                 "thread while it computes the next N (0: all at once; default: the config's, 32)")
      ->check(CLI::Range(-1, 1024));
  app.add_option("--fleet-sizes", o.fleet_sizes, "drone counts of the scale section")
      ->delimiter(',')
      ->check(CLI::Range(1, static_cast<int>(skein::core::kMaxDrones)));
  app.add_option("--latency-sizes", o.latency_sizes,
                 "drone counts of the latency section, smallest first (default 3,64,200)")
      ->delimiter(',')
      ->check(CLI::Range(1, static_cast<int>(skein::core::kMaxDrones)));
  app.add_option("--loop-rates", o.loop_rates,
                 "loop rates (Hz) of the loop section, each beside cyclictest (default "
                 "50,100,500)")
      ->delimiter(',')
      ->check(CLI::Range(1.0, 1000.0));
  app.add_option("--dds", o.dds,
                 "the loop and latency sections without the DDS bridge (off), with it (on: a "
                 "dds: section, loopback only), or both side by side (default off)")
      ->check(CLI::IsMember({"off", "on", "both"}));
  auto* ch = app.add_flag("--child", o.child, "internal: one fleet run, JSON line on stdout");
  ch->group("");
  app.add_flag("--child-remote", o.child_remote, "internal: the remote section's run")->group("");
  app.add_option("--drones", o.drones, "internal (--child)")
      ->group("")
      ->check(CLI::Range(1, static_cast<int>(skein::core::kMaxDrones)));
  app.add_option("--rate", o.rate, "internal (--child)")->group("")->check(CLI::Range(1.0, 1000.0));
  app.add_flag("--fifo", o.fifo, "internal (--child)")->group("");
  app.add_flag("--sniff", o.sniff, "internal (--child)")->group("");
  app.add_flag("--align", o.align, "internal (--child): loop.align_to_mocap")->group("");
  app.add_flag("--dds-child", o.dds_child, "internal (--child): the DDS bridge on")->group("");
  app.add_option("--cyclictest-slice-s", o.cyclictest_slice_s,
                 "internal (--child): cyclictest slices in the window (the loop section)")
      ->group("")
      ->check(CLI::Range(0.0, 60.0));
}

/// Every section asked for, in order, into one JSON document and its targets.
json run_sections(const Cli& o, const bench::RunContext& ctx, std::vector<bench::Target>& targets) {
  auto want = [&](const char* s) { return o.only.find(s) != std::string::npos; };
  json out;
  out["quick"] = o.quick;
  out["seconds_per_sample"] = o.seconds;
  out["loop_seconds"] = ctx.loop_seconds;
  out["loadavg_at_start"] = bench::loadavg();
  out["cpus"] = std::thread::hardware_concurrency();
  out["load_threads"] = ctx.load_threads;
  out["pin"] = {{"loop_cpu", ctx.loop_cpu}, {"io_cpu", ctx.io_cpu}};
  out["nice"] = ctx.nice;
  out["frame_spin_us"] = ctx.frame_spin_us;
  out["rc_chunk"] = ctx.rc_chunk;
  out["loop"] = json::array();
  out["latency_us"] = json::array();
  out["scale"] = json::array();
  const bench::LoadSample whole;
  const bench::BusyLoad busy(ctx.load_threads);  // for the whole run
  if (want("parse")) {
    std::fprintf(stderr, "skein-bench: parse costs ...\n");
    out["parse_ns"] = bench::parse_costs();
  }
  if (want("scale")) bench::run_scale(ctx, o.fleet_sizes, out, targets);
  bench::per_drone_targets(out, targets);
  if (want("latency")) bench::run_latency(ctx, out);
  if (want("loop")) bench::run_loop(ctx, out, targets);
  if (want("floor") || want("latency")) {  // the latency targets are ratios to it
    std::fprintf(stderr, "skein-bench: send floor ...\n");
    bench::run_floor(o.latency_sizes, out);
  }
  bench::latency_targets(ctx, out, targets);
  if (want("remote")) bench::run_remote(ctx, out);
  // How loaded the machine was: every figure above shares the CPUs with it.
  const json m = whole.end();
  out["loadavg_at_end"] = m["loadavg_end"];
  out["steal_pct"] = m["steal_pct"];
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"skein-bench: loop timing, latency, scale and parse costs of the Skein daemon"};
  Cli o;
  add_options(app, o);
  CLI11_PARSE(app, argc, argv);

  if (o.seconds <= 0) o.seconds = o.quick ? 3 : 10;
  if (!o.pin.empty()) {
    std::string why;
    if (!bench::parse_pin(o.pin, o.loop_cpu, o.io_cpu, why)) {
      std::fprintf(stderr, "skein-bench: %s\n", why.c_str());
      return 2;
    }
    // The config's own rule (loop.cpu, io.cpu: a CPU this machine has), before any fleet run.
    const auto lr = skein::config::load_config_string(
        bench::lab_yaml(1, 50, false, false, "/tmp", o.loop_cpu, o.io_cpu), "--pin");
    if (!lr.ok()) {
      std::fprintf(stderr, "skein-bench: %s", skein::config::format_errors(lr.errors).c_str());
      return 2;
    }
  }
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
    a.loop_cpu = o.loop_cpu;
    a.io_cpu = o.io_cpu;
    a.nice = o.nice;
    a.frame_spin_us = o.frame_spin_us;
    a.rc_chunk = o.rc_chunk;
    a.dds = o.dds_child;
    a.cyclictest_slice_s = o.cyclictest_slice_s;
    std::printf("\n%s\n", bench::child_run(a).dump().c_str());
    return 0;
  }

  if (o.child_remote) {
    spdlog::set_level(spdlog::level::warn);
    std::printf("\n%s\n", bench::remote_child_run(o.sim, o.seconds).dump().c_str());
    return 0;
  }

  std::vector<bench::Target> targets;
  bench::RunContext ctx{self,   o.sim,      o.seconds, o.latency_sizes,
                        o.load, o.loop_cpu, o.io_cpu,  o.loop_rates};
  ctx.nice = o.nice;
  ctx.loop_seconds = o.loop_seconds > 0 ? o.loop_seconds : o.quick ? o.seconds : 20;
  ctx.frame_spin_us = o.frame_spin_us;
  ctx.rc_chunk = o.rc_chunk;
  ctx.dds_modes =
      o.dds == "both" ? std::vector<bool>{false, true} : std::vector<bool>{o.dds == "on"};
  json out = run_sections(o, ctx, targets);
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
