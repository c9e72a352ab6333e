// The NatNet Source: a receiver thread that handshakes with Motive (CONNECT -> SERVERINFO ->
// REQUEST_MODELDEF -> MODELDEF), keeps the connection alive, decodes every FRAMEOFDATA (on the
// command socket or the data port, unicast or multicast) and writes each bound body into the
// PoseBuffer in Skein's Z-up world. Nothing here runs in the control loop.
#pragma once

#include <memory>
#include <vector>

#include "skein/mocap/options.hpp"
#include "skein/mocap/pose_buffer.hpp"
#include "skein/mocap/source.hpp"

namespace skein::mocap {

/// A NatNet client for `cfg` (server_ip, command_port, data_port, local_ip, multicast,
/// multicast_group, multicast_interface, up_axis). Bindings with id < 0 are resolved by name
/// from MODELDEF. Sockets are opened by start(). Not control-loop safe.
std::unique_ptr<Source> make_natnet_source(const SourceOptions& cfg,
                                           std::vector<BodyBinding> bindings, PoseBuffer& buffer);

}  // namespace skein::mocap
