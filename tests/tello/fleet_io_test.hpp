// Shared by the FleetIo tests: their fixed test ports, a bounded poll, and the Tello options that
// point FleetIo at a test's own local address.
#pragma once

#include <chrono>
#include <functional>
#include <string>
#include <thread>

#include "skein/tello/options.hpp"

namespace skein::test {

constexpr unsigned short kDronePort = 31889;
constexpr unsigned short kStatePort = 31890;
constexpr unsigned short kCmdLocalPort = 31900;

/// Polls `cond` every 2 ms for up to 5 s (a hang guard, not a timing assertion).
inline bool wait_for(const std::function<bool()>& cond) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (std::chrono::steady_clock::now() < end) {
    if (cond()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return cond();
}

/// FleetIo's side on `local_ip` (31900 commands, 31890 state), drones on 31889, 1 s timeouts.
inline tello::FleetOptions fleet_test_config(const std::string& local_ip) {
  tello::FleetOptions c;
  c.local_ip = local_ip;
  c.command_local_port = kCmdLocalPort;
  c.state_port = kStatePort;
  c.drone_port = kDronePort;
  c.command_timeout_s = 1.0;
  return c;
}

}  // namespace skein::test
