// The `drones:` list and the `leader:` reference. Not control-loop safe (allocates).
#include <string>

#include "sections.hpp"

namespace skein::config::detail {

namespace {

std::string drone_names(const Config& c) {
  std::string s;
  for (const auto& d : c.drones) s += (s.empty() ? "" : ", ") + d.name;
  return s;
}

}  // namespace

void read_drones(Reader& r, const YAML::Node& n, Config& c) {
  const std::string p = "drones";
  if (!r.check_sequence(n, p, kMaxDrones, true)) return;
  if (n.size() == 0) {
    r.error(n, p, "needs at least one drone (the leader)");
    return;
  }
  for (std::size_t i = 0; i < n.size(); ++i) {
    const YAML::Node d = n[i];
    const std::string dp = index_path(p, i);
    if (!r.check_map(d, dp, {"name", "ip", "body_id", "body_name"}, true)) continue;
    DroneConfig drone;
    if (r.get_string(d, dp, "name", drone.name, true) && !is_plain_name(drone.name)) {
      r.error(Reader::child(d, "name"), join_path(dp, "name"),
              "must be 1..64 letters, digits, '_' or '-' (got '" + drone.name + "')");
      drone.name.clear();
    }
    if (r.get_ipv4(d, dp, "ip", drone.ip, true) && !is_unicast_ipv4(drone.ip)) {
      r.error(Reader::child(d, "ip"), join_path(dp, "ip"),
              "must be the drone's unicast address (got " + drone.ip + ")");
      drone.ip.clear();
    }
    // Bodies bind by name unless told otherwise: body_id no longer defaults to the position in
    // the list (with streaming ids unlike list positions that flew a drone on another's pose).
    const bool has_id = r.get_int(d, dp, "body_id", drone.body_id, Range::non_negative());
    if (!has_id) drone.body_id = -1;
    const bool has_body = r.get_string(d, dp, "body_name", drone.body_name);
    if (!has_body && !has_id) drone.body_name = drone.name;

    // Uniqueness against the drones before this one: report at this one, naming the other.
    for (std::size_t j = 0; j < c.drones.size(); ++j) {
      const DroneConfig& o = c.drones[j];
      const std::string other = index_path(p, j) + " (" + o.name + ")";
      if (!drone.name.empty() && drone.name == o.name)
        r.error(Reader::child(d, "name"), join_path(dp, "name"),
                "duplicate drone name '" + drone.name + "' (also " + index_path(p, j) + ")");
      if (!drone.ip.empty() && drone.ip == o.ip)
        r.error(Reader::child(d, "ip"), join_path(dp, "ip"),
                "two drones on one IP: " + drone.ip + " is also " + other);
      if (has_id && drone.body_id == o.body_id)
        r.error(Reader::child(d, "body_id"), join_path(dp, "body_id"),
                "two drones on one rigid-body id: " + std::to_string(drone.body_id) + " is also " +
                    other);
      if (!drone.body_name.empty() && drone.body_name == o.body_name)
        r.error(has_body ? Reader::child(d, "body_name") : d, join_path(dp, "body_name"),
                "two drones on one rigid-body name: '" + drone.body_name + "' is also " + other +
                    (has_body ? "" : " (body_name defaults to the drone's name)"));
    }
    c.drones.push_back(std::move(drone));
  }
}

void read_leader(Reader& r, const YAML::Node& root, Config& c) {
  if (!r.get_string(root, "", "leader", c.leader, true)) return;
  if (c.drones.empty()) return;  // already reported
  if (c.drone_index(c.leader) < 0) {
    r.error(Reader::child(root, "leader"), "leader",
            "leader must be one of the drones (" + drone_names(c) + "); got '" + c.leader + "'");
    c.leader.clear();
  }
}

}  // namespace skein::config::detail
