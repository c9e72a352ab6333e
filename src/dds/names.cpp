// Topic and type names, and the Cyclone configuration string (see names.hpp).
#include "skein/dds/names.hpp"

namespace skein::dds {

bool cyclone_thread_name(std::string_view n) noexcept {
  auto starts = [n](std::string_view p) { return n.substr(0, p.size()) == p; };
  return n == "gc" || n == "lease" || n == "fsm" || n == "tev" || starts("recv") ||
         starts("tev.") || starts("dq.") || starts("xmit.");
}

std::string dds_topic(std::string_view ros_topic) {
  std::string t = "rt";
  if (ros_topic.empty() || ros_topic.front() != '/') t += '/';
  t += ros_topic;
  return t;
}

std::string drone_topic(std::string_view ns, std::string_view drone, std::string_view leaf) {
  std::string t(ns);
  t += '/';
  t += drone;
  t += '/';
  t += leaf;
  return t;
}

std::string fleet_topic(std::string_view ns, std::string_view leaf) {
  std::string t(ns);
  t += '/';
  t += leaf;
  return t;
}

std::string dds_type(std::string_view ros_type) {
  // pkg/msg/Name -> pkg::msg::dds_::Name_
  const std::size_t a = ros_type.find('/');
  const std::size_t b = ros_type.rfind('/');
  if (a == std::string_view::npos || a == b) return std::string(ros_type);
  std::string t(ros_type.substr(0, a));
  t += "::";
  t += ros_type.substr(a + 1, b - a - 1);
  t += "::dds_::";
  t += ros_type.substr(b + 1);
  t += '_';
  return t;
}

std::string cyclone_config(const DdsOptions& o, const char* env_uri) {
  const bool env = env_uri != nullptr && *env_uri != '\0';
  // The lab's CYCLONEDDS_URI chooses the interfaces when it is set (Cyclone refuses one
  // selected twice); dds.interface applies without it.
  const bool itf = !o.interface.empty() && !env;
  std::string c;
  if (env) {
    c = env_uri;
    c += ',';
  }
  c += "<CycloneDDS><Domain id=\"any\">";
  if (itf || !o.peers.empty()) {
    c += "<General>";
    if (itf) c += "<Interfaces><NetworkInterface name=\"" + o.interface + "\"/></Interfaces>";
    if (!o.peers.empty()) c += "<AllowMulticast>false</AllowMulticast>";
    c += "</General>";
  }
  if (!o.peers.empty()) {
    c += "<Discovery><ParticipantIndex>auto</ParticipantIndex><Peers>";
    for (const std::string& p : o.peers) c += "<Peer address=\"" + p + "\"/>";
    c += "</Peers></Discovery>";
  }
  // One receive thread on a socket waitset Cyclone wakes itself: with several (0.10's default
  // on Linux) each blocks in recvmsg and dds_delete wakes it with a packet to its own port,
  // which a firewall dropping the DDS ports also drops: the teardown then never returns
  // (eclipse-cyclonedds issue 1916, default changed by PR 1920 after 0.10).
  c += "<Internal><MultipleReceiveThreads>false</MultipleReceiveThreads></Internal>";
  c += "</Domain></CycloneDDS>";
  return c;
}

}  // namespace skein::dds
