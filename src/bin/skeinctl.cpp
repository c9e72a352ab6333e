// skeinctl: the operator's command line for skeind, over its control socket (JSON lines; see
// include/skein/daemon/control_socket.hpp; the client side is daemon/ctl_client.hpp).
//   skeinctl [--socket P] [--config FILE] [--json] COMMAND
// Exit codes: 0 accepted, 1 refused by the daemon, 2 usage error, 3 cannot connect / no reply.
#include <CLI/CLI.hpp>
#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "skein/core/limits.hpp"
#include "skein/daemon/ctl_client.hpp"
#include "skein/daemon/lab_tools.hpp"

using nlohmann::json;
using namespace skein::daemon::ctl;

int main(int argc, char** argv) {
  CLI::App app{
      "skeinctl: operate the Skein flight daemon (skeind) over its control socket.\n"
      "Exit codes: 0 accepted, 1 refused by the daemon, 2 usage error, 3 cannot connect."};
  std::string socket, config_file;
  bool raw = false;
  app.add_option(
      "--socket", socket,
      "control socket path (default: from --config, else " + std::string(kDefaultSocket) + ")");
  app.add_option("--config", config_file, "skeind's config file (its control_socket.path is used)");
  app.add_flag("--json", raw, "print the daemon's raw JSON reply");
  app.require_subcommand(1);

  bool watch_flag = false;
  double interval = 1.0;
  auto* st = app.add_subcommand("status", "show fleet, loop and drone status");
  st->add_flag("--watch", watch_flag, "redraw live until interrupted");
  st->add_option("--interval", interval, "seconds between redraws (--watch)")
      ->check(CLI::Range(0.05, 3600.0));
  std::vector<std::string> status_drones;
  std::size_t status_offset = 0, status_limit = 0;
  st->add_option("--drone", status_drones, "only this drone (repeatable, or a comma list)");
  constexpr auto kMax = skein::core::kMaxDrones;
  st->add_option("--offset", status_offset, "page: skip the first K drones selected")
      ->check(CLI::Range(std::size_t{0}, kMax));
  st->add_option("--limit", status_limit, "page: at most N drones")
      ->check(CLI::Range(std::size_t{1}, kMax));

  auto* pre = app.add_subcommand(
      "preflight",
      "check the lab before takeoff (every `start` runs the same checks); exit 0 all pass, 1 any "
      "fails");
  pre->add_flag("--json", raw, "print the daemon's raw JSON reply");

  std::string formation, trajectory;
  auto* start = app.add_subcommand("start", "take off and fly the mission");
  start->add_option("--formation", formation, "formation name (default from the config)");
  start->add_option("--trajectory", trajectory, "trajectory name (default from the config)");
  auto* stop = app.add_subcommand("stop", "end the mission: land all and idle");
  std::string name;
  auto* form = app.add_subcommand("formation", "switch formation while flying");
  form->add_option("NAME", name, "formation name")->required();
  auto* traj = app.add_subcommand("trajectory", "switch the leader's trajectory");
  traj->add_option("NAME", name, "trajectory name")->required();
  auto* hold = app.add_subcommand("hold", "every drone holds its position");
  std::string drone;
  auto* land = app.add_subcommand("land", "land one drone, or all");
  land->add_option("DRONE", drone, "drone name (default: all)");
  bool yes = false;
  auto* emergency = app.add_subcommand("emergency", "MOTORS OFF on every drone (they fall)");
  emergency->add_flag("--yes", yes, "confirm: cut the motors now");
  auto* reload = app.add_subcommand("reload", "re-read and validate the config file");
  std::vector<std::string> ident_drones;
  std::string axes;
  double ident_timeout = 600.0;
  auto* ident = app.add_subcommand(
      "identify",
      "identification flight: rc steps on each axis of each drone (one at a time, every "
      "supervisor rule on), then fit k, tau and delay per axis and write control.calibration");
  ident->add_option("DRONE", ident_drones, "drones to identify (default: all, up to 16)");
  ident->add_option("--axes", axes, "comma-separated axes of x,y,z,yaw (default: all)");
  ident->add_option("--timeout", ident_timeout, "seconds to wait for the result")
      ->check(CLI::Range(1.0, 7200.0));

  auto* lab = app.add_subcommand("lab", "lab bring-up: find the drones, station mode");
  lab->require_subcommand(1);
  ScanOptions scan_opt;
  bool scan_json = false, scan_yaml_flag = false;
  auto* scan = lab->add_subcommand(
      "scan", "every Tello that answers on the subnets: address, serial, battery, SDK, SNR");
  scan->add_option("--subnet", scan_opt.subnets,
                   "CIDR to sweep, repeatable (default: the --config's tello.discovery)");
  scan->add_flag("--json", scan_json, "print JSON");
  scan->add_flag("--yaml", scan_yaml_flag, "print a drones: section to paste into the config");
  scan->add_option("--rate", scan_opt.rate_hz, "datagrams per second (default 200)")
      ->check(CLI::Range(1.0, 10000.0));
  scan->add_option("--timeout", scan_opt.timeout_s, "seconds the sweep takes at most (default 10)")
      ->check(CLI::Range(0.1, 600.0));
  scan->add_option("--bind", scan_opt.bind_ip, "local IPv4 address of the own socket (0.0.0.0)");
  StationOptions station_opt;
  auto* station_cmd = lab->add_subcommand(
      "station", "put one Tello EDU, reached on its own Wi-Fi, into station mode (ap)");
  station_cmd->add_option("--ssid", station_opt.ssid, "the lab router's 2.4 GHz network")
      ->required();
  station_cmd->add_option("--password", station_opt.password, "its password")->required();
  station_cmd->add_option("--drone-ip", station_opt.drone_ip,
                          "the drone's address (default 192.168.10.1, its own access point)");
  station_cmd->add_option("--timeout", station_opt.timeout_s, "seconds to wait for each reply")
      ->check(CLI::Range(0.1, 60.0));
  station_cmd->add_option("--bind", station_opt.bind_ip, "local IPv4 address (0.0.0.0)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : kUsage;
  }
  if (!watch_flag && st->count("--interval") > 0) {
    std::cerr << "skeinctl: --interval needs --watch\n";
    return kUsage;
  }
  if (!std::isfinite(interval)) return kUsage;

  if (lab->got_subcommand(scan)) {
    if (scan_json && scan_yaml_flag) {
      std::cerr << "skeinctl: lab scan takes --json or --yaml, not both\n";
      return kUsage;
    }
    const ScanFormat f = scan_yaml_flag       ? ScanFormat::yaml
                         : (scan_json || raw) ? ScanFormat::json
                                              : ScanFormat::table;
    return lab_scan(scan_opt, socket, config_file, f, std::cout, std::cerr);
  }
  if (lab->got_subcommand(station_cmd)) {
    try {
      return station(station_opt, std::cout, std::cerr);
    } catch (const Failure& f) {
      std::cerr << "skeinctl: " << f.message << "\n";
      return f.code;
    }
  }

  json req;
  if (app.got_subcommand(st)) {
    req = status_request(status_drones, status_offset, status_limit);
  } else if (app.got_subcommand(pre)) {
    req = {{"cmd", "preflight"}};
  } else if (app.got_subcommand(start)) {
    req = {{"cmd", "start"}};
    if (!formation.empty()) req["formation"] = formation;
    if (!trajectory.empty()) req["trajectory"] = trajectory;
  } else if (app.got_subcommand(stop)) {
    req = {{"cmd", "stop"}};
  } else if (app.got_subcommand(form)) {
    req = {{"cmd", "formation"}, {"name", name}};
  } else if (app.got_subcommand(traj)) {
    req = {{"cmd", "trajectory"}, {"name", name}};
  } else if (app.got_subcommand(hold)) {
    req = {{"cmd", "hold"}};
  } else if (app.got_subcommand(land)) {
    req = {{"cmd", "land"}};
    if (!drone.empty()) req["drone"] = drone;
  } else if (app.got_subcommand(emergency)) {
    if (!yes) {
      std::cerr << "skeinctl: emergency cuts the motors of every drone (they fall).\n"
                   "          Repeat with --yes to do it: skeinctl emergency --yes\n";
      return kUsage;
    }
    req = {{"cmd", "emergency"}, {"confirm", true}};
  } else if (app.got_subcommand(reload)) {
    req = {{"cmd", "reload"}};
  } else if (app.got_subcommand(ident)) {
    std::string list;
    for (const std::string& d : ident_drones) list += (list.empty() ? "" : ",") + d;
    req = {{"cmd", "identify"}};
    if (!list.empty()) req["drones"] = list;
    if (!axes.empty()) req["axes"] = axes;
  } else {
    std::cerr << app.help();
    return kUsage;
  }

  try {
    const std::string path = socket_path(socket, config_file);
    Connection c(path);
    if (app.got_subcommand(st) && watch_flag) return watch(c, req, raw, interval);
    if (app.got_subcommand(ident)) return identify(c, req, raw, ident_timeout);
    return run_one(c, req, raw);
  } catch (const Failure& f) {
    std::cerr << "skeinctl: " << f.message << "\n";
    return f.code;
  } catch (const std::exception& e) {
    std::cerr << "skeinctl: " << e.what() << "\n";
    return kNoConnect;
  }
}
