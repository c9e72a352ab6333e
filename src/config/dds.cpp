// The `dds:` section (dds/options.hpp): the DDS bridge that makes the flight visible to ROS 2
// tools and lets a ROS node lead it (issue 15). A build without Cyclone DDS (SKEIN_WITH_DDS
// undefined) refuses the whole section: skeind could not honour it.
#include <algorithm>
#include <cmath>
#include <string>

#include "skein/core/cross_switch.hpp"

#include "sections.hpp"

namespace skein::config::detail {

namespace {

bool is_ros_namespace(const std::string& s) noexcept {
  // "/" then names of letters, digits and '_' separated by single '/', no trailing '/'.
  if (s.size() < 2 || s.front() != '/' || s.back() == '/') return false;
  char prev = '/';
  for (std::size_t i = 1; i < s.size(); ++i) {
    const char c = s[i];
    const bool word =
        (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
    if (c == '/' ? prev == '/' : !word) return false;
    if (prev == '/' && c >= '0' && c <= '9') return false;  // a ROS name starts with a letter
    prev = c;
  }
  return true;
}

}  // namespace

const Fields<DdsConfig>& dds_fields() {
  using D = DdsConfig;
  static const Fields<D> fields = {
      flag("enabled", &D::enabled),
      custom<D>("namespace",
                [](Reader& r, const YAML::Node& n, const std::string& p, D& d) {
                  std::string ns;
                  if (!r.get_string(n, p, "namespace", ns)) return false;
                  if (!is_ros_namespace(ns)) {
                    r.error(Reader::child(n, "namespace"), join_path(p, "namespace"),
                            "must be a ROS namespace: '/' then names of letters, digits and '_' "
                            "(each starting with a letter), separated by '/' (got '" +
                                ns + "')");
                    return false;
                  }
                  d.ns = ns;
                  return true;
                }),
      // ROS 2 domain ids: 0..232 (Cyclone's port formula leaves room for no more).
      integer("domain", &D::domain, Range::closed(0, 232)),
      custom<D>("peers",
                [](Reader& r, const YAML::Node& n, const std::string& p, D& d) {
                  const YAML::Node list = Reader::child(n, "peers");
                  const std::string lp = join_path(p, "peers");
                  if (!r.check_sequence(list, lp, 64)) return false;
                  if (!list.IsDefined() || list.IsNull()) return true;
                  bool ok = true;
                  std::vector<std::string> peers;
                  for (std::size_t k = 0; k < list.size(); ++k) {
                    const YAML::Node item = list[k];
                    const std::string ip = item.IsScalar() ? item.Scalar() : std::string();
                    if (!is_unicast_ipv4(ip)) {
                      r.error(item, lp + "[" + std::to_string(k) + "]",
                              "must be a unicast IPv4 address (got '" + ip + "')");
                      ok = false;
                    }
                    peers.push_back(ip);
                  }
                  if (ok) d.peers = peers;
                  return ok;
                }),
      custom<D>("interface",
                [](Reader& r, const YAML::Node& n, const std::string& p, D& d) {
                  std::string itf;
                  if (!r.get_string(n, p, "interface", itf, false, false)) return false;
                  if (!itf.empty() && (itf.size() > 15 || !is_plain_name(itf))) {
                    r.error(Reader::child(n, "interface"), join_path(p, "interface"),
                            "must be a network interface name (e.g. lo, eth0; got '" + itf + "')");
                    return false;
                  }
                  d.interface = itf;
                  return true;
                }),
      integer("publish_divisor", &D::publish_divisor, Range::closed(1, 1000)),
      number("reference_timeout_s", &D::reference_timeout_s, Range::open_closed(0, 10)),
      custom<D>("daemon_id",
                [](Reader& r, const YAML::Node& n, const std::string& p, D& d) {
                  std::string id;
                  if (!r.get_string(n, p, "daemon_id", id)) return false;
                  if (id.empty() || id.size() > 31 || !is_plain_name(id)) {
                    r.error(Reader::child(n, "daemon_id"), join_path(p, "daemon_id"),
                            "must be 1-31 letters, digits, '_' or '-' (got '" + id + "')");
                    return false;
                  }
                  d.daemon_id = id;
                  return true;
                }),
      custom<D>("remote_leader",
                [](Reader& r, const YAML::Node& n, const std::string& p, D& d) {
                  std::string name;
                  if (!r.get_string(n, p, "remote_leader", name)) return false;
                  if (name.empty() || !is_plain_name(name)) {
                    r.error(Reader::child(n, "remote_leader"), join_path(p, "remote_leader"),
                            "must be the remote leader drone's name: letters, digits, '_' or '-' "
                            "(got '" +
                                name + "')");
                    return false;
                  }
                  d.remote_leader = name;
                  return true;
                }),
      custom<D>("follower_daemons",
                [](Reader& r, const YAML::Node& n, const std::string& p, D& d) {
                  const YAML::Node list = Reader::child(n, "follower_daemons");
                  const std::string lp = join_path(p, "follower_daemons");
                  // ControlStep's cross-daemon switch holds kMaxFollowerDaemons.
                  if (!r.check_sequence(list, lp, core::kMaxFollowerDaemons)) return false;
                  if (!list.IsDefined() || list.IsNull()) return true;
                  bool ok = true;
                  std::vector<std::string> ids;
                  for (std::size_t k = 0; k < list.size(); ++k) {
                    const YAML::Node item = list[k];
                    const std::string id = item.IsScalar() ? item.Scalar() : std::string();
                    if (id.empty() || id.size() > 31 || !is_plain_name(id)) {
                      r.error(item, lp + "[" + std::to_string(k) + "]",
                              "must be a daemon_id: 1-31 letters, digits, '_' or '-' (got '" + id +
                                  "')");
                      ok = false;
                    } else if (std::find(ids.begin(), ids.end(), id) != ids.end()) {
                      r.error(item, lp + "[" + std::to_string(k) + "]",
                              "daemon '" + id + "' is listed twice");
                      ok = false;
                    }
                    ids.push_back(id);
                  }
                  if (ok) d.follower_daemons = ids;
                  return ok;
                }),
      custom<D>("accept_commands",
                [](Reader& r, const YAML::Node& n, const std::string& p, D& d) {
                  bool accept = false;
                  if (!r.get_bool(n, p, "accept_commands", accept)) return false;
                  if (accept) {
                    r.error(Reader::child(n, "accept_commands"), join_path(p, "accept_commands"),
                            "operator commands over DDS are not implemented (plain DDS has no "
                            "authentication; use skeinctl): set false or remove it");
                    return false;
                  }
                  d.accept_commands = false;
                  return true;
                }),
  };
  return fields;
}

void read_dds(Reader& r, const YAML::Node& root, DdsConfig& d) {
  const YAML::Node n = Reader::child(root, "dds");
  if (!n.IsDefined()) return;
#ifndef SKEIN_WITH_DDS
  (void)d;
  r.error(Reader::key_node(root, "dds"), "dds",
          "skeind was built without DDS (Cyclone DDS was not found at build time: install "
          "cyclonedds-dev and cyclonedds-tools, tools/setup, and rebuild), so a dds: section "
          "cannot be honoured; remove it");
  return;
#else
  d.present = true;
  read_fields(r, n, "dds", dds_fields(), d);
#endif
}

std::string remote_leader_of(const YAML::Node& root) {
  const YAML::Node dds = Reader::child(root, "dds");
  if (!dds.IsDefined() || !dds.IsMap()) return {};
  const YAML::Node n = Reader::child(dds, "remote_leader");
  return n.IsDefined() && n.IsScalar() ? n.Scalar() : std::string();
}

void check_remote_leader(Reader& r, const YAML::Node& root, const Config& c) {
  const std::string& name = c.dds.remote_leader;
  if (name.empty()) return;
  const YAML::Node at = Reader::child(Reader::child(root, "dds"), "remote_leader");
  if (c.drone_index(name) >= 0)
    r.error(at, "dds.remote_leader",
            "'" + name +
                "' is one of this daemon's drones: remote_leader names the leader "
                "another daemon flies (remove it here, or remove the drone)");
  else if (!c.leader.empty() && c.leader != name)  // empty: a bad `leader:`, reported
    r.error(at, "dds.remote_leader",
            "must be the config's leader '" + c.leader +
                "' (or leave `leader:` out): the "
                "followers here follow the remote leader");
  if (!c.dds.enabled)
    r.error(at, "dds.remote_leader",
            "needs dds.enabled: true (the remote leader's state comes over DDS)");
  // Its state (core::FollowerSample) carries at most kMaxDaemonDrones drones.
  if (c.drones.size() > core::kMaxDaemonDrones)
    r.error(Reader::child(root, "drones"), "drones",
            "a follower daemon (dds.remote_leader) flies at most " +
                std::to_string(core::kMaxDaemonDrones) + " drones (got " +
                std::to_string(c.drones.size()) + ")");
}

}  // namespace skein::config::detail
