// The simulated lab at run time: one process, one boost::asio::io_context on one thread.
//  - per drone a UDP socket on <drone ip>:<tello.drone_port> (8889) speaking the Tello SDK; replies
//    go to the sender's IP:port; `command` starts ~10 Hz state datagrams to the sender's
//    IP:<tello.state_port> (8890), sent from the drone's own socket. A drone in sim.access_point
//    listens at its access-point address instead until `ap` reboots it into station mode; after
//    every reboot the socket is rebound if the address changed (`ap`, a pending `dhcp` fault), the
//    old address then silent. Serials: drones[].serial, else 0TQZKSIM%06zu by position;
//    sim.plain_tello drones run TelloModel::plain;
//  - a physics timer (sim.physics_hz, absolute deadlines) stepping the World, the drones' timers,
//    the ground-truth CSV and the scenario's timed faults;
//  - a mocap timer (mocap.rate_hz) building noisy, optionally delayed, optionally Y-up frames with
//    per-body occlusion and stream stalls, handed to the mocap servers; `swap` exchanges two
//    bodies' poses, `hide` leaves a body out, `up_axis` changes the convention mid-run;
//  - a fault endpoint (UDP on sim.control, loopback) taking fault lines (faults.hpp) and answering
//    `ok` / `error <why>`; also `pose <drone>` -> `ok x y z yaw motor` (m, rad) for tests/tools.
// Nothing here is a control loop; the lab is the daemon's outside world.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "skein/sim/faults.hpp"
#include "skein/sim/sim_config.hpp"

namespace skein::sim {

/// One rigid body of a mocap frame, already in the mocap world convention (sim.up_axis).
struct MocapBody {
  int id = 0;
  std::string name;
  core::Vec3 position = core::Vec3::Zero();
  core::Quat orientation = core::Quat::Identity();
  bool valid = true;    // tracking valid (`occlude` clears it)
  bool present = true;  // in the stream at all (`hide` clears it)
};

struct LabOptions {
  SimConfig config;
  double realtime_factor = 1.0;  // sim seconds per wall second
  double bench_s = 0.0;          // > 0: run this long (wall), print CPU vs wall, exit
  double stats_s = 0.0;          // > 0: print the on-time line (Lab::stats_line) this often
};

class Lab {
 public:
  /// Builds the world and the drones (no sockets yet). Throws std::runtime_error on a bad
  /// scenario file or ground-truth path.
  explicit Lab(LabOptions options);
  ~Lab();
  Lab(const Lab&) = delete;
  Lab& operator=(const Lab&) = delete;

  /// Binds every socket (throws std::runtime_error naming the address on failure), prints the
  /// ready line to stdout, then runs until stop(), SIGINT/SIGTERM or the bench time.
  void run();
  /// Thread-safe: makes run() return.
  void stop();

  /// Applies a fault now (on the lab's thread). Returns "ok" or "error <why>".
  std::string apply(const FaultEvent& e);
  /// Handles one fault-endpoint line; returns the reply. Besides the faults and `pose`, `stats`
  /// answers "ok " + the on-time line.
  std::string control_line(const std::string& line);

  /// Whether the sim keeps its own schedule, so a bench can tell its figures are not the sim's:
  /// "physics T late L max_late_ms M mocap T late L max_late_ms M" (T ticks run, L of them
  /// started after the next one was due, M the worst start past its deadline). Printed every
  /// --stats-s, at the end of --bench-s, and answered to the fault line `stats`. Call on the
  /// lab's thread (control_line does).
  std::string stats_line() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace skein::sim
