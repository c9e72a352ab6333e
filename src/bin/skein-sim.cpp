// skein-sim: the simulated lab (Tello drones speaking the UDP SDK, a mocap server, faults,
// ground truth) on loopback. See README "skein-sim" and include/skein/sim/lab.hpp.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <exception>

#include "skein/core/limits.hpp"
#include "skein/sim/lab.hpp"
#include "skein/sim/sim_config.hpp"

int main(int argc, char** argv) {
  CLI::App app{"skein-sim: simulated Tello drones and motion capture on loopback"};
  std::string config_path = "config/sim.yaml", mocap, ground_truth, truth, scenario, control,
              firmware;
  int drones = 0;
  double auto_land_s = 0, rt_factor = 1.0, bench_s = 0, stats_s = 0, battery_drain = -1;
  app.add_option("--config", config_path, "lab description (YAML)")->check(CLI::ExistingFile);
  app.add_option("--drones", drones,
                 "override the drone count: uav1..uavN at 127.0.0.11.. (240 per /24: "
                 "uav241 at 127.0.1.11, see README)")
      ->check(CLI::Range(1, static_cast<int>(skein::core::kMaxDrones)));
  bool print_drones = false;
  app.add_flag("--print-drones", print_drones,
               "print the lab's drones (after --drones) as one JSON array and exit, binding "
               "nothing: [{\"name\", \"ip\", \"serial\", \"body_id\", \"body_name\"}, ...]");
  app.add_option("--mocap", mocap, "mocap protocol to serve")
      ->check(CLI::IsMember({"natnet", "vrpn"}));
  app.add_option("--firmware", firmware,
                 "override sim.firmware: realistic (real Tello EDU behaviour) or ideal (clean, "
                 "instant replies)")
      ->check(CLI::IsMember({"realistic", "ideal"}));
  app.add_option("--ground-truth", ground_truth, "CSV file for the ground truth");
  app.add_option("--truth", truth,
                 "JSON file for every drone's true dynamics (k, tau, delay per axis), at start");
  app.add_option("--scenario", scenario, "fault scenario YAML")->check(CLI::ExistingFile);
  app.add_option("--control", control, "fault endpoint IPV4:PORT (UDP)");
  app.add_option("--auto-land-s", auto_land_s, "auto-land after this many seconds of silence")
      ->check(CLI::PositiveNumber);
  app.add_option("--battery-drain", battery_drain, "battery drain while flying, percent per second")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--realtime-factor", rt_factor, "sim seconds per wall second")
      ->check(CLI::Range(0.01, 100.0));
  app.add_option("--bench-s", bench_s, "run this many seconds, print CPU vs wall time, exit")
      ->check(CLI::PositiveNumber);
  app.add_option("--stats-s", stats_s,
                 "print 'skein-sim stats: physics T late L max_late_ms M mocap ...' this often")
      ->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);

  try {
    skein::sim::LabOptions opt;
    opt.config = skein::sim::load_sim_config(config_path);
    auto& c = opt.config;
    if (drones > 0) skein::sim::set_drone_count(c.lab, drones);
    if (print_drones) {
      std::printf("%s\n", skein::sim::drones_json(c.lab).c_str());
      return 0;
    }
    if (mocap == "natnet") c.lab.mocap.protocol = skein::config::MocapProtocol::natnet;
    if (mocap == "vrpn") c.lab.mocap.protocol = skein::config::MocapProtocol::vrpn;
    if (firmware == "realistic") c.sim.tello.firmware = skein::sim::Firmware::realistic;
    if (firmware == "ideal") c.sim.tello.firmware = skein::sim::Firmware::ideal;
    if (!ground_truth.empty()) c.sim.ground_truth = ground_truth;
    if (!truth.empty()) c.sim.truth_file = truth;
    if (!scenario.empty()) c.sim.scenario = scenario;
    if (!control.empty()) skein::sim::parse_endpoint(control, c.sim.control_ip, c.sim.control_port);
    if (auto_land_s > 0) c.sim.tello.auto_land_s = auto_land_s;
    if (battery_drain >= 0) c.sim.tello.battery_drain_pct_per_s = battery_drain;
    opt.realtime_factor = rt_factor;
    opt.bench_s = bench_s;
    opt.stats_s = stats_s;
    skein::sim::Lab lab(std::move(opt));
    lab.run();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "skein-sim: %s\n", e.what());
    return 1;
  }
  return 0;
}
