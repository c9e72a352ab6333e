// The one rc stick command of the house: what the control law outputs (formation_law.hpp), what
// FleetIo's mailbox carries (tello::RcCommand) and what the wire text encodes (tello::encode_rc).
// A plain value; control-loop safe to copy.
#pragma once

namespace skein::core {

/// Tello rc channels, each in -100..100.
struct Rc {
  int a = 0;  // right (+) / left (-)
  int b = 0;  // forward (+) / back (-)
  int c = 0;  // up (+) / down (-)
  int d = 0;  // clockwise (+) / counter-clockwise (-), seen from above
};

}  // namespace skein::core
