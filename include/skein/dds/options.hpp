// The DDS bridge's options (the `dds:` config section; issue 15). Header only and free of
// Cyclone: the config reads it in every build, and a build without Cyclone DDS refuses a `dds:`
// section (config/sections.cpp says skeind was built without DDS).
#pragma once

#include <string>
#include <vector>

namespace skein::dds {

struct DdsOptions {
  bool present = false;       // the config had a `dds:` section (loader)
  bool enabled = false;       // publish and subscribe
  std::string ns = "/skein";  // `namespace`: the ROS namespace of every topic but /tf
  int domain = 0;             // DDS domain id (ROS_DOMAIN_ID)
  // Unicast discovery peers (IPv4 addresses), added to Cyclone's own configuration
  // (CYCLONEDDS_URI is honoured unchanged when empty).
  std::vector<std::string> peers;
  // The network interface Cyclone uses when CYCLONEDDS_URI is not set ("" = Cyclone's own
  // choice; with CYCLONEDDS_URI set, its interfaces). `lo` keeps the simulated lab on loopback.
  // With peers, multicast is turned off.
  std::string interface;
  int publish_divisor = 1;           // publish every Nth loop tick's state (rate = loop rate / N)
  double reference_timeout_s = 0.5;  // external leader reference older than this -> hold, land
  bool accept_commands = false;      // operator commands over DDS: not implemented (refused)
  // Several daemons (README "Several daemons"). This daemon's name in the leader share and in
  // logs: letters, digits, '_' and '-'.
  std::string daemon_id = "skeind";
  // The leader another daemon flies ("" = none: this daemon has its own leader and shares it on
  // <ns>/leader/share). Set: none of `drones` is the leader, the config's `leader` is this name
  // (or absent), and this daemon's drones follow the shared leader (core/remote_leader.hpp).
  std::string remote_leader;
  // The follower daemons (their daemon_id) that fly followers of this daemon's leader. Formation
  // switches across daemons are not implemented yet: with any listed, `formation` is refused
  // (a switch here would move only this daemon's followers, past the others' slots).
  std::vector<std::string> follower_daemons;
};

}  // namespace skein::dds
