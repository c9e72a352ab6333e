// The micro benchmarks: the cost of the daemon's decoders on the wire formats it reads, each
// decoding a datagram encoded by the sim (or written as the firmware sends it), many times:
//   natnet_per_body   a NatNet 3.0 FRAMEOFDATA with the decoder's capacity of rigid bodies, per
//   body vrpn_per_message  one VRPN tracker message (framing + Pos_Quat body) tello_state       one
//   Tello SDK 2.0 state datagram
// in ns, with natnet_frame_bodies and an "<x>_error" key for a decode that failed.
#pragma once

#include <nlohmann/json.hpp>

namespace skein::bench {

nlohmann::json parse_costs();

}  // namespace skein::bench
