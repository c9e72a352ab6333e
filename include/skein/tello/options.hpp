// The Tello part's own options: where the fleet's sockets are, its timeouts and retries, and the
// drones' addresses. Plain values, no YAML: the config maps its `tello:`, `drones:` and
// `safety.link_timeout_s` onto them (config/to_parts.hpp), tests and tools fill them directly.
#pragma once

#include <string>
#include <vector>

namespace skein::tello {

/// One drone as FleetIo sees it: a name (for error texts), its IPv4 address (station mode; it
/// listens on UDP drone_port) and/or its serial number (its `sn?` reply). A drone named by serial
/// alone ("" ip) is found by the discovery sweep over TelloOptions::discovery.
struct DroneAddress {
  std::string name;    // "uav1"
  std::string ip;      // "192.168.1.11"; "" = resolve the serial by discovery
  std::string serial;  // "0TQZH79ED00W3D"; "" = not checked
};

/// FleetIo's sockets and each Link's timing: the config's `tello:` section is exactly this
/// (config::TelloConfig is an alias). LinkParams::from maps the seconds to ns.
struct TelloOptions {
  std::string local_ip = "0.0.0.0";  // local address for the command and state sockets
  int command_local_port = 8889;     // ONE fixed local port for all drones' commands
  int state_port = 8890;             // where drones send state (fixed by the firmware)
  int drone_port = 8889;             // the drones' command port
  double command_timeout_s = 1.0;    // reply timeout for ordinary commands
  double takeoff_timeout_s = 20.0;   // takeoff/land may take several seconds before "ok"
  int retries = 3;                   // retries of commands whose repetition is harmless
  double keepalive_s = 5.0;          // max silence before a keepalive (auto-land is at 15 s)
  // Subnets (CIDR, tello/cidr.hpp) swept with `command` + `sn?` to find drones named by serial.
  // No default: without it every drone needs its ip.
  std::vector<std::string> discovery;
  // While a drone named by serial alone is unresolved, or its link is lost while it is on the
  // ground, the sweep runs again this often (a rebooted drone may have a new DHCP address).
  double discovery_interval_s = 10.0;
};

/// What FleetIo takes: the `tello:` options plus the link timeout (the config keeps it under
/// `safety:`, config/to_parts.hpp joins them).
struct FleetOptions : TelloOptions {
  double link_timeout_s = 3.0;  // no state/reply for this long -> link lost
};

}  // namespace skein::tello
