// Drives an in-process skein-sim NatNet server for the mocap client tests: polls it (CONNECT,
// REQUEST_MODELDEF, KEEPALIVE), sends a frame whenever a client is connected, until `done` or
// `max_iters` rounds of 2 ms (a bounded failure guard, not a timing assertion).
#pragma once

#include <unistd.h>

#include <functional>

#include "skein/sim/natnet_server.hpp"

namespace skein::sim::test {

inline bool pump(NatNetServer& srv, const std::function<FrameIn(int)>& frame,
                 const std::function<bool()>& done, int max_iters = 2500) {
  for (int i = 0; i < max_iters; ++i) {
    srv.poll();
    if (frame && srv.clients() > 0) srv.send_frame(frame(i));
    if (done()) return true;
    ::usleep(2000);
  }
  return false;
}

}  // namespace skein::sim::test
