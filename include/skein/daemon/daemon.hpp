// skeind's wiring: load the config, bind every socket (mocap source, Tello fleet I/O, control
// socket), start the threads (mocap receiver, Tello I/O, control socket, flight-log writer,
// switch planner, control loop), tell systemd READY=1, and run until SIGTERM/SIGINT.
//
// Signals (signalfd on the main thread; blocked in every other thread):
//   SIGTERM/SIGINT  land every drone, wait until all are down (or shutdown_timeout_s), exit 0
//   SIGHUP          reload the config file (validated outside the loop; refused reloads logged)
//   SIGUSR1         only with --debug-allow-stall: the loop sleeps 3 s at its next tick (the
//                   watchdog test's stall; WATCHDOG=1 stops while the heartbeat does not move)
// The main thread also feeds the systemd watchdog (WATCHDOG=1 only while the loop's heartbeat
// advances), sends STATUS= on every fleet state change, and opens/closes flight-log flights
// (a flight opens when the fleet leaves idle and closes when it is idle again).
#pragma once

#include <functional>
#include <iosfwd>
#include <memory>
#include <string>

namespace skein::daemon {

class FlightStack;

/// A part that runs beside the flight stack on threads of its own (the DDS bridge, dds/bridge.hpp):
/// made once the control loop runs, destroyed last (the loop and the I/O stopped, the flight
/// log closed: its teardown may end the process when it cannot finish). It only reads the
/// stack's published state and writes its lock-free inputs (FlightStack::reference()).
class Sidecar {
 public:
  virtual ~Sidecar() = default;
};
/// Makes the sidecar for a stack (null: none); throws std::runtime_error when it cannot start.
using SidecarFactory = std::function<std::unique_ptr<Sidecar>(FlightStack&)>;

struct DaemonOptions {
  std::string config_path;
  std::string socket_path;  // "" = control_socket.path from the config
  std::string log_dir;      // "" = flight_log.directory from the config
  bool allow_debug_stall = false;
  double shutdown_timeout_s = 60.0;
  SidecarFactory sidecar;  // skeind built with DDS: dds::make_bridge
};

/// `skeind --check-config FILE`: validates the file; errors (file:line:col: path: message) to
/// `err`, a one-line summary to `out`. Returns the exit code: 0 valid, 1 invalid.
int check_config(const std::string& path, std::ostream& out, std::ostream& err);

/// Runs the daemon until SIGTERM/SIGINT. Returns the exit code (1: bad config or a socket that
/// cannot be bound, with the reason logged).
int run_daemon(const DaemonOptions& options);

}  // namespace skein::daemon
