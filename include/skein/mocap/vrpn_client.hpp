// The VRPN tracker client (TCP-only mode, the `name@tcp://host:port` path): connects to
// server:vrpn_port, swaps cookies, learns sender/type ids from the server's descriptions, and
// writes every `vrpn_Tracker Pos_Quat` of a bound tracker (tracker name == rigid-body name) into
// the PoseBuffer. Reconnects by itself when the server goes away or restarts. VRPN has no
// tracking-valid flag: an occluded body simply stops arriving, which the loop sees as a growing
// mocap age. Liveness as the library's clients do it (vrpn_BaseClass.C, see vrpn.hpp): it pings the
// server from every bound tracker (once a second here, always) and times the pongs (SourceStats
// pings, pongs, ping_rtt_ms, pong_overdue after 3 s unanswered); a ping from the server is
// answered.
#pragma once

#include <memory>
#include <vector>

#include "skein/mocap/source.hpp"

namespace skein::mocap {

/// Not control-loop safe (allocates; the returned Source owns a thread once started).
std::unique_ptr<Source> make_vrpn_source(const SourceOptions& cfg,
                                         std::vector<BodyBinding> bindings, PoseBuffer& buffer);

}  // namespace skein::mocap
