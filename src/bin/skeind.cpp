// skeind: the Skein flight daemon (see include/skein/daemon/daemon.hpp).
//   skeind --config FILE [--log-dir DIR] [--socket PATH]
//   skeind --check-config FILE        validate and exit 0/1, errors as file:line:col
#include <CLI/CLI.hpp>

#include <iostream>

#include "skein/daemon/daemon.hpp"
#if SKEIN_WITH_DDS
#include "skein/dds/bridge.hpp"
#endif

int main(int argc, char** argv) {
  CLI::App app{"skeind: flies a formation of Tello drones from motion-capture poses"};
  skein::daemon::DaemonOptions o;
  std::string check;
  app.add_option("--config", o.config_path, "config file (YAML)");
  app.add_option("--check-config", check, "validate FILE, print errors, exit 0 (valid) or 1");
  app.add_option("--log-dir", o.log_dir, "flight-log directory (overrides flight_log.directory)");
  app.add_option("--socket", o.socket_path, "control socket path (overrides control_socket.path)");
  app.add_option("--shutdown-timeout", o.shutdown_timeout_s,
                 "seconds to wait for every drone to land on SIGTERM/SIGINT")
      ->check(CLI::PositiveNumber);
  // Hidden, for the watchdog integration test: SIGUSR1 stalls the loop for 3 s.
  app.add_flag("--debug-allow-stall", o.allow_debug_stall)->group("");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (!check.empty()) return skein::daemon::check_config(check, std::cout, std::cerr);
  if (o.config_path.empty()) {
    std::cerr << "skeind: --config FILE is required (or --check-config FILE)\n";
    return 2;
  }
#if SKEIN_WITH_DDS
  o.sidecar = skein::dds::make_bridge;
#endif
  return skein::daemon::run_daemon(o);
}
