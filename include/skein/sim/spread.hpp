// Per-drone dynamics spread (sim.dynamics.spread) and the truth file that reports it.
//
// Drone i's dynamics are drawn from a generator seeded by (seed, i) alone, so its draw does not
// depend on the fleet size. With U(a, b) uniform on [a, b] and p = k_pct / 100, per axis:
//   k_axis   = nominal full-stick value * U(1 - p, 1 + p)     (x forward, y lateral, z, yaw)
//   tau_axis ~ U(tau_s) for x, y, z;   tau_yaw ~ U(tau_s) * (tau_yaw_s / tau_xy_s)  (nominal ratio)
//   delay    ~ U(delay_s), one per drone, for all its rc channels.
// The truth is in core/axis_model.hpp's units: k in m/s (rad/s for yaw) per rc unit = full-stick
// value / 100, tau and delay in s; x = rc b, y = -rc a, z = rc c, yaw = -rc d.
// Everything here runs once at start: not control-loop safe (allocates).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "skein/config/config.hpp"
#include "skein/core/axis_model.hpp"
#include "skein/sim/world.hpp"

namespace skein::sim {

/// sim.dynamics.spread. enabled = false: every drone flies the nominal `dynamics:` values.
struct DynamicsSpread {
  bool enabled = false;
  std::uint64_t seed = 1;  // default: sim.seed
  double k_pct = 30.0;     // gains within +-k_pct % of nominal, [0, 90]
  double tau_min_s = 0.25, tau_max_s = 0.6;
  double delay_min_s = 0.06, delay_max_s = 0.16;
};

/// Drone i's dynamics: `nominal` with its rc response (gains, taus, delay) drawn as in the header
/// comment; `nominal` itself when the spread is off. Deterministic in (spread.seed, i).
Dynamics drone_dynamics(const Dynamics& nominal, const DynamicsSpread& spread, std::size_t i);

/// The dynamics of drones 0..n-1 (drone_dynamics each); empty when the spread is off, so that the
/// World keeps its one shared Dynamics.
std::vector<Dynamics> fleet_dynamics(const Dynamics& nominal, const DynamicsSpread& spread,
                                     std::size_t n);

/// A body's rc response as the axis model states it (k_neg 0: symmetric).
core::DroneModel axis_truth(const Dynamics& d);

/// The truth file's JSON text: {"spread", "seed", "drones": [{"name", "ip", "x": {"k", "tau_s",
/// "delay_s"}, "y", "z", "yaw"}, ...]}, drone i from world.dynamics(i).
std::string truth_json(const std::vector<config::DroneConfig>& drones, const World& world,
                       const DynamicsSpread& spread);

/// One log line for a drone's drawn dynamics ("uav1 dynamics: x k 0.0151 tau 0.412 s, ...").
std::string truth_line(const std::string& name, const core::DroneModel& m);

/// Writes truth_json to `path`. Throws std::runtime_error naming the path if it cannot.
void write_truth_file(const std::string& path, const std::vector<config::DroneConfig>& drones,
                      const World& world, const DynamicsSpread& spread);

}  // namespace skein::sim
