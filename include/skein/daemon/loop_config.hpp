// The config adapters of the control loop: they map a config::Config onto the core's params
// (the supervisor's thresholds, the law's gains) and resolve generated formations to listed
// slots. They live in daemon, not config, so that config stays independent of the parts.
// All not control-loop safe (they run when a config is built, before it reaches the loop).
#pragma once

#include "skein/config/config.hpp"
#include "skein/core/formation_law.hpp"
#include "skein/core/supervisor.hpp"
#include "skein/core/tuning.hpp"

namespace skein::daemon {

/// Replaces every generated formation (`generate:`) by a listed one: the followers in config
/// order take make_v/make_column/... slots. Call on every config before it reaches the loop.
/// Not control-loop safe. Throws std::invalid_argument if the formation is not listable.
void resolve_generated_formations(config::Config& cfg);

/// The supervisor thresholds from a config's safety and control sections. Not control-loop safe.
core::SupervisorParams supervisor_params(const config::Config& cfg);
/// Drone i's law gains (the PIDs of eq. 10-12, the optional feed-forward): control's manual gains,
/// or with control.tuning auto SIMC's (core/tuning.hpp) from its model `m` (x and y share one PID:
/// tuned on xy_tuning_model(m).x); the model also drives the feed-forward. Not control-loop safe in
/// spirit (called at construction and reload; it does not allocate).
core::LawGains law_gains(const config::ControlConfig& c, const core::DroneModel& m);
/// The one axis x and y are tuned on: the mean of their gains, the larger tau and delay.
core::DroneModel xy_tuning_model(const core::DroneModel& m) noexcept;

}  // namespace skein::daemon
