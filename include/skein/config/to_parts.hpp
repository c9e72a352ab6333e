// The adapters: config -> each part's options. The ONE place where the config's sections are
// mapped onto the parts' own option structs (tello::FleetOptions, tello::DroneAddress,
// mocap::BodyBinding); the parts never see config. Sections that are a part's options as they
// stand are aliases in config.hpp (mocap: = mocap::SourceOptions, loop: = daemon::LoopOptions)
// and need no adapter. All of these allocate: not control-loop safe.
#pragma once

#include <vector>

#include "skein/config/config.hpp"
#include "skein/core/preflight.hpp"
#include "skein/mocap/options.hpp"
#include "skein/tello/options.hpp"

namespace skein::config {

/// FleetIo's options: the `tello:` section plus safety.link_timeout_s. Not control-loop safe.
tello::FleetOptions fleet_options(const Config& c);

/// The drones' names and addresses, in config order (FleetIo's drone i is config drone i).
/// Not control-loop safe.
std::vector<tello::DroneAddress> drone_addresses(const std::vector<DroneConfig>& drones);

/// One binding per drone, slot = the drone's index: name = body_name, id = body_id (the config
/// loader already defaulted body_name to the drone's name when neither was given); for VRPN an
/// id-only drone is tracked under its drone name. The one place the daemon and skein-bench build
/// bindings. Not control-loop safe (allocates).
std::vector<mocap::BodyBinding> bindings_for(const std::vector<DroneConfig>& drones,
                                             MocapProtocol protocol);

/// What preflight takes from the config besides its own section: the geofence, the minimum
/// separation and battery floor (safety:), the expected mocap rate and up axis (mocap:), and the
/// Tello link's own airborne rule and state-rate window. Not control-loop safe.
core::PreflightLimits preflight_limits(const Config& c);

}  // namespace skein::config
