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

#include "skein/daemon/ctl_client.hpp"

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

  json req;
  if (app.got_subcommand(st)) {
    req = {{"cmd", "status"}};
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
    if (app.got_subcommand(st) && watch_flag) return watch(c, raw, interval);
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
