// The adapters config -> parts' options (see to_parts.hpp).
#include "skein/config/to_parts.hpp"

#include <utility>

#include "skein/tello/link.hpp"

namespace skein::config {

tello::FleetOptions fleet_options(const Config& c) {
  tello::FleetOptions o;
  static_cast<tello::TelloOptions&>(o) = c.tello;
  o.link_timeout_s = c.safety.link_timeout_s;
  return o;
}

core::PreflightLimits preflight_limits(const Config& c) {
  core::PreflightLimits l;
  l.geofence_min = c.safety.geofence_min;
  l.geofence_max = c.safety.geofence_max;
  l.min_separation_m = c.safety.min_separation_m;
  l.battery_floor_pct = c.safety.battery_floor_pct;
  l.mocap_rate_hz = c.mocap.rate_hz;
  l.up_axis = c.mocap.up_axis;
  l.airborne_tof_cm = tello::LinkParams::from(fleet_options(c)).airborne_tof_cm;
  l.state_window_s = static_cast<double>(tello::LinkQuality::kStateWindowNs) * 1e-9;
  return l;
}

std::vector<tello::DroneAddress> drone_addresses(const std::vector<DroneConfig>& drones) {
  std::vector<tello::DroneAddress> out;
  out.reserve(drones.size());
  for (const DroneConfig& d : drones) out.push_back(tello::DroneAddress{d.name, d.ip, d.serial});
  return out;
}

std::vector<mocap::BodyBinding> bindings_for(const std::vector<DroneConfig>& drones,
                                             MocapProtocol protocol) {
  std::vector<mocap::BodyBinding> out;
  out.reserve(drones.size());
  for (std::size_t i = 0; i < drones.size(); ++i) {
    const DroneConfig& d = drones[i];
    mocap::BodyBinding b{d.body_name, d.body_id, i};
    // VRPN addresses trackers by name only: an id-only drone is its drone name.
    if (protocol == MocapProtocol::vrpn && b.name.empty()) b.name = d.name;
    out.push_back(std::move(b));
  }
  return out;
}

}  // namespace skein::config
