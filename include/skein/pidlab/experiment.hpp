// The paper's numerical experiment (Sec. 3, Fig. 8/9): one plant, one set of PID gains, each
// anti-windup strategy run on the same scenario:
//   t = 0        set-point steps from y0 = 0 to `setpoint` (1000)
//   t = t_dist   set-point steps to `disturbance` (1200): the paper's "larger expectation
//                introduced at 400 ms as a disturbance"
//   horizon      1500 ms, fixed step dt = 1 ms, controller and plant at the same rate.
// Not for the control loop (allocates the series).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "skein/core/pid.hpp"
#include "skein/pidlab/plant.hpp"

namespace skein::pidlab {

struct Scenario {
  double setpoint = 1000.0;
  double disturbance = 1200.0;
  double t_dist_s = 0.4;
  double horizon_s = 1.5;
  double dt_s = 0.001;
  double settle_band = 0.02;  // 2 % bands for settling (of the first step) and recovery
};

/// Empty when usable, else a message naming the bad field.
std::string check_scenario(const Scenario& s);

/// The one gain set shared by every strategy (tuned on the default plant so that the plain PID
/// visibly winds up): Kp 0.8, Ki 3.0 /s, Kd 0.02 s, u_max 100; strategy parameters
/// nu 0.7, e_max 20 (units), i_max 0 (= u_max), kb 0 (= Ki/Kp), d_cutoff 0 (off).
core::PidGains default_gains() noexcept;

/// One run, one sample per tick: t_s[k] = k*dt, the set-point, the plant output y, the error
/// e = setpoint - y fed to the PID, the saturated command u and the regime of that update.
struct Trace {
  core::AntiWindup strategy = core::AntiWindup::none;
  std::vector<double> t_s, setpoint, output, error, command;
  std::vector<core::PidRegime> regime;
};

struct Metrics {
  double overshoot_pct = 0.0;             // over the first set-point, t < t_dist
  std::optional<double> rise_time_s;      // 10 -> 90 % of the first step
  std::optional<double> settling_time_s;  // 2 % of the first step, within t < t_dist
  double iae = 0.0;                       // whole horizon, units*s
  std::optional<double> recovery_time_s;  // from t_dist until within 2 % of the new set-point
  double max_abs_command = 0.0;           // max |u| sent to the plant
  int regime_counts[3] = {0, 0, 0};       // updates per PidRegime (normal, limited, frozen)
};

/// Runs one strategy: gains.anti_windup is replaced by `strategy`. Preconditions: check_scenario
/// is empty (otherwise an empty trace is returned).
Trace simulate(const Plant& plant, core::PidGains gains, core::AntiWindup strategy,
               const Scenario& sc);

/// Metrics of one trace on its scenario.
Metrics evaluate(const Trace& tr, const Scenario& sc);

struct StrategyResult {
  Trace trace;
  Metrics metrics;
};

/// Every strategy of core::kAllAntiWindup, in that order, on the same plant and gains.
std::vector<StrategyResult> run_all(const Plant& plant, const core::PidGains& gains,
                                    const Scenario& sc);

}  // namespace skein::pidlab
