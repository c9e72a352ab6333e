// The `drones:` list and the `leader:` reference. Not control-loop safe (allocates).
#include <string>

#include "sections.hpp"
#include "skein/tello/sdk.hpp"

namespace skein::config::detail {

namespace {

std::string drone_names(const Config& c) {
  std::string s;
  for (const auto& d : c.drones) s += (s.empty() ? "" : ", ") + d.name;
  return s;
}

}  // namespace

const Fields<DroneConfig>& drone_fields() {
  using D = DroneConfig;
  static const Fields<D> fields = {
      text("name", &D::name, true)
          .with_rule([](Reader& r, const YAML::Node& d, const std::string& dp, D& drone,
                        const Reads& got) {
            if (got("name") && !is_plain_name(drone.name)) {
              r.error(Reader::child(d, "name"), join_path(dp, "name"),
                      "must be 1..64 letters, digits, '_' or '-' (got '" + drone.name + "')");
              drone.name.clear();
            }
          }),
      ipv4("ip", &D::ip)
          .with_rule([](Reader& r, const YAML::Node& d, const std::string& dp, D& drone,
                        const Reads& got) {
            if (got("ip") && !is_unicast_ipv4(drone.ip)) {
              r.error(Reader::child(d, "ip"), join_path(dp, "ip"),
                      "must be the drone's unicast address (got " + drone.ip + ")");
              drone.ip.clear();
            }
          }),
      text("serial", &D::serial)
          .with_rule([](Reader& r, const YAML::Node& d, const std::string& dp, D& drone,
                        const Reads& got) {
            if (got("serial") && !tello::is_serial(drone.serial)) {
              r.error(Reader::child(d, "serial"), join_path(dp, "serial"),
                      "must be the drone's `sn?` reply: 1..32 letters and digits (got '" +
                          drone.serial + "')");
              drone.serial.clear();
            }
          }),
      // Bodies bind by name unless told otherwise: body_id no longer defaults to the position in
      // the list (with streaming ids unlike list positions that flew a drone on another's pose).
      integer("body_id", &D::body_id, Range::non_negative())
          .with_rule(
              [](Reader&, const YAML::Node&, const std::string&, D& drone, const Reads& got) {
                if (!got("body_id")) drone.body_id = -1;
              }),
      text("body_name", &D::body_name)
          .with_rule(
              [](Reader&, const YAML::Node&, const std::string&, D& drone, const Reads& got) {
                if (!got("body_name") && !got("body_id")) drone.body_name = drone.name;
              }),
  };
  return fields;
}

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
    DroneConfig drone;
    const std::optional<Reads> got = read_fields(r, d, dp, drone_fields(), drone, true);
    if (!got) continue;
    if (!Reader::has(d, "ip") && !Reader::has(d, "serial"))
      r.error(d, dp, "needs its ip, or its serial (found by tello.discovery), or both");
    const bool has_id = (*got)("body_id");
    const bool has_body = (*got)("body_name");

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
      if (!drone.serial.empty() && drone.serial == o.serial)
        r.error(Reader::child(d, "serial"), join_path(dp, "serial"),
                "two drones with one serial: " + drone.serial + " is also " + other);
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

void check_discovery(Reader& r, const YAML::Node& root, const Config& c) {
  if (!c.tello.discovery.empty()) return;
  const YAML::Node drones = Reader::child(root, "drones");
  for (std::size_t i = 0; i < c.drones.size() && i < drones.size(); ++i)
    if (c.drones[i].ip.empty() && !c.drones[i].serial.empty())
      r.error(drones[i], index_path("drones", i),
              "drone " + c.drones[i].name + " has a serial and no ip: tello.discovery must list " +
                  "the subnets to find it in (e.g. [192.168.10.0/24])");
}

void read_leader(Reader& r, const YAML::Node& root, Config& c) {
  // A follower daemon's leader is flown elsewhere (dds.remote_leader): `leader:` may be left out,
  // and names no drone of this config (check_remote_leader checks the rest).
  const std::string remote = remote_leader_of(root);
  if (!remote.empty() && !Reader::has(root, "leader")) {
    c.leader = remote;
    return;
  }
  if (!r.get_string(root, "", "leader", c.leader, true)) return;
  if (c.drones.empty()) return;  // already reported
  if (c.drone_index(c.leader) < 0 && (remote.empty() || c.leader != remote)) {
    r.error(Reader::child(root, "leader"), "leader",
            "leader must be one of the drones (" + drone_names(c) + ")" +
                (remote.empty() ? std::string() : " or dds.remote_leader '" + remote + "'") +
                "; got '" + c.leader + "'");
    c.leader.clear();
  }
}

}  // namespace skein::config::detail
