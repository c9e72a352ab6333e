// The VRPN tracker client (TCP-only mode, the `name@tcp://host:port` path): connects to
// server:vrpn_port, swaps cookies, learns sender/type ids from the server's descriptions, and
// writes every `vrpn_Tracker Pos_Quat` of a bound tracker (tracker name == rigid-body name) into
// the PoseBuffer. Reconnects by itself when the server goes away or restarts. VRPN has no
// tracking-valid flag: an occluded body simply stops arriving, which the loop sees as a growing
// mocap age. Liveness with the library's ping/pong (vrpn_BaseClass.C, see vrpn.hpp): once a second,
// always, ONE ping per connection, from the trackers the server has named in turn (round-robin),
// so 1000 trackers cost what 3 do; the pongs are timed (SourceStats pings, pongs, ping_rtt_ms,
// pong_overdue after 3 s unanswered). A ping from the server is answered.
#pragma once

#include <memory>
#include <vector>

#include "skein/mocap/source.hpp"

namespace skein::mocap {

/// Not control-loop safe (allocates; the returned Source owns a thread once started).
std::unique_ptr<Source> make_vrpn_source(const SourceOptions& cfg,
                                         std::vector<BodyBinding> bindings, PoseBuffer& buffer);

}  // namespace skein::mocap
