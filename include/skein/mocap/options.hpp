// The mocap part's own options: which backend, where its server is, the world convention, and
// which rigid body feeds which pose-buffer slot. Plain values, no YAML: the config's `mocap:`
// section IS these options (config::MocapConfig is an alias), and config/to_parts.hpp builds the
// bindings from the config's drones.
#pragma once

#include <cstddef>
#include <string>

#include "skein/core/geometry.hpp"

namespace skein::mocap {

enum class Protocol { natnet, vrpn };

/// One Source's options (make_source picks the backend by `protocol`; each backend reads the
/// fields it documents).
struct SourceOptions {
  Protocol protocol = Protocol::natnet;
  std::string server_ip = "127.0.0.2";
  std::string local_ip = "0.0.0.0";  // local address the client binds
  int command_port = 1510;           // NatNet command port on the server
  int data_port = 1511;              // NatNet data port
  int vrpn_port = 3883;              // VRPN TCP port
  bool multicast = false;            // NatNet multicast (else unicast)
  std::string multicast_group = "239.255.42.99";
  std::string multicast_interface;         // local interface address for the group join
  double rate_hz = 120.0;                  // expected stream rate (server rate in the sim)
  core::UpAxis up_axis = core::UpAxis::Z;  // world convention of the mocap system
};

/// Which rigid body feeds which pose-buffer slot. NatNet: `name` binds through the server's model
/// definitions, `id` (>= 0) by streaming id, both must agree with the definitions; VRPN matches
/// the tracker by `name`.
struct BodyBinding {
  std::string name;  // "" = bind by id alone (NatNet)
  int id = -1;       // -1 = not configured
  std::size_t slot = 0;
};

}  // namespace skein::mocap
