// skein-pidlab's outputs of one experiment (run_all): the time series as CSV, the metrics as
// JSON keyed by strategy, and the text table. Times in ms; a metric not reached is "-" / null.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "skein/core/pid.hpp"
#include "skein/pidlab/experiment.hpp"
#include "skein/pidlab/plant.hpp"

namespace skein::pidlab {

/// t_ms, setpoint, then per strategy <s>_output, <s>_error, <s>_u. False: the file could not be
/// written.
bool write_csv(const std::string& path, const std::vector<StrategyResult>& rs);

/// {strategy: {overshoot_pct, rise_time_ms, settling_time_ms, iae, recovery_time_ms}}.
nlohmann::json metrics_json(const std::vector<StrategyResult>& rs);

/// The table: the plant and gains, the scenario (times as given in ms), one line per strategy.
std::string metrics_table(const Plant& plant, const core::PidGains& g, const Scenario& sc,
                          double t_dist_ms, double horizon_ms, double dt_ms,
                          const std::vector<StrategyResult>& rs);

}  // namespace skein::pidlab
