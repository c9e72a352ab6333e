// The `dds:` section: read key by key, errors at file:line:col; in a build without Cyclone DDS the
// section itself is the error.
#include <catch2/catch.hpp>

#include "test_loader_helpers.hpp"

using namespace skein::config;
using namespace skein::config::test;

namespace {
const std::string kSection = R"(dds:
  enabled: true
  namespace: /lab/skein
  domain: 7
  interface: lo
  peers: [127.0.0.1, 10.1.2.3]
  publish_divisor: 2
  reference_timeout_s: 0.4
  accept_commands: false
)";
}  // namespace

#if SKEIN_WITH_DDS

TEST_CASE("dds section: absent is off, present is read key by key") {
  const LoadResult plain = load_config_string(kBase, "base.yaml");
  REQUIRE(plain.ok());
  CHECK_FALSE(plain.config->dds.enabled);
  CHECK(plain.config->dds.ns == "/skein");

  const LoadResult r = load_config_string(kBase + kSection, "dds.yaml");
  INFO(format_errors(r.errors));
  REQUIRE(r.ok());
  const DdsConfig& d = r.config->dds;
  CHECK(d.enabled);
  CHECK(d.ns == "/lab/skein");
  CHECK(d.domain == 7);
  CHECK(d.interface == "lo");
  CHECK(d.peers == std::vector<std::string>{"127.0.0.1", "10.1.2.3"});
  CHECK(d.publish_divisor == 2);
  CHECK(d.reference_timeout_s == 0.4);
  CHECK_FALSE(d.accept_commands);
}

TEST_CASE("dds section: bad values are reported at the value with the rule") {
  const std::string base = kBase + kSection;
  const auto check = [&](const char* what, const std::string& from, const std::string& to,
                         const std::string& path, const std::string& target,
                         const std::string& message) {
    check_rule({what, from, to, path, to, target, message}, base);
  };
  check("a namespace without /", "namespace: /lab/skein", "namespace: skein", "dds.namespace",
        "skein", "must be a ROS namespace");
  check("a namespace with //", "namespace: /lab/skein", "namespace: /lab//skein", "dds.namespace",
        "/lab//skein", "must be a ROS namespace");
  check("domain out of range", "domain: 7", "domain: 300", "dds.domain", "300", "[0, 232]");
  check("a peer that is no address", "peers: [127.0.0.1, 10.1.2.3]", "peers: [127.0.0.1, lab-pc]",
        "dds.peers[1]", "lab-pc", "unicast IPv4");
  check("a multicast peer", "peers: [127.0.0.1, 10.1.2.3]", "peers: [239.255.0.1]", "dds.peers[0]",
        "239.255.0.1", "unicast IPv4");
  check("an interface with a space", "interface: lo", "interface: \"e th0\"", "dds.interface",
        "\"e th0\"", "network interface name");
  check("divisor 0", "publish_divisor: 2", "publish_divisor: 0", "dds.publish_divisor", "0",
        "[1, 1000]");
  check("timeout 0", "reference_timeout_s: 0.4", "reference_timeout_s: 0",
        "dds.reference_timeout_s", "0", "(0, 10]");
  check("commands over DDS", "accept_commands: false", "accept_commands: true",
        "dds.accept_commands", "true", "not implemented");
  check("a typo", "domain: 7", "domian: 7", "dds.domian", "domian", "did you mean 'domain'");
}

namespace {
// Daemon B of two: uav2 and uav3 follow uav1, which another daemon flies.
std::string follower_daemon(const std::string& leader_line) {
  std::string b = edit(kBase + kSection, "  - {name: uav1, ip: 127.0.0.11, body_id: 1}\n", "");
  b = edit(b, "leader: uav1\n", leader_line);
  return b + "  daemon_id: lab-b\n  remote_leader: uav1\n";
}
}  // namespace

TEST_CASE("dds section: a follower daemon names the remote leader") {
  for (const std::string& line : {std::string(), std::string("leader: uav1\n")}) {
    INFO("leader line: '" << line << "'");
    const LoadResult r = load_config_string(follower_daemon(line), "b.yaml");
    INFO(format_errors(r.errors));
    REQUIRE(r.ok());
    CHECK(r.config->dds.remote_leader == "uav1");
    CHECK(r.config->dds.daemon_id == "lab-b");
    CHECK(r.config->leader == "uav1");
    CHECK(r.config->drone_index("uav1") < 0);
  }
  const LoadResult a = load_config_string(kBase + kSection, "a.yaml");
  REQUIRE(a.ok());
  CHECK(a.config->dds.remote_leader.empty());  // default: this daemon has its own leader
  CHECK(a.config->dds.daemon_id == "skeind");
  CHECK(a.config->dds.follower_daemons.empty());
  const LoadResult a2 =
      load_config_string(kBase + kSection + "  follower_daemons: [lab-b, lab_c]\n", "a2.yaml");
  INFO(format_errors(a2.errors));
  REQUIRE(a2.ok());
  CHECK(a2.config->dds.follower_daemons == std::vector<std::string>{"lab-b", "lab_c"});
}

TEST_CASE("dds section: a formation names a follower daemon's drone only with follower_daemons") {
  const std::string remote = "      uav3: [-0.8, -0.8]\n      uav9: [-1.6, 0.0]\n";
  check_rule({"a formation slot for a drone of no daemon", "      uav3: [-0.8, -0.8]\n", remote,
              "formations.triangle.slots.uav9", "uav9: [-1.6", "uav9",
              "unknown drone 'uav9' (not in drones; a follower daemon's drone needs "
              "dds.follower_daemons)"},
             kBase + kSection);
  const LoadResult a = load_config_string(edit(kBase, "      uav3: [-0.8, -0.8]\n", remote) +
                                              kSection + "  follower_daemons: [lab-b]\n",
                                          "a.yaml");
  INFO(format_errors(a.errors));
  REQUIRE(a.ok());
  const auto& tri = a.config->formations[0];
  CHECK(tri.drones == std::vector<std::string>{"uav2", "uav3", "uav9"});
  CHECK(tri.slots[2].lx == -1.6);
}

TEST_CASE("dds section: remote_leader and daemon_id rules at file:line:col") {
  const std::string b = follower_daemon("");
  const auto check = [&](const char* what, const std::string& base, const std::string& from,
                         const std::string& to, const std::string& path, const std::string& target,
                         const std::string& message) {
    check_rule({what, from, to, path, to, target, message}, base);
  };
  check("remote leader is one of our drones", kBase + kSection + "  remote_leader: uav1\n",
        "remote_leader: uav1", "remote_leader: uav2", "dds.remote_leader", "uav2",
        "is one of this daemon's drones");
  check_rule(
      {"remote leader is not the config's leader", "remote_leader: uav1", "remote_leader: uav9",
       "leader", "leader: uav1", "uav1", "or dds.remote_leader 'uav9'; got 'uav1'"},
      follower_daemon("leader: uav1\n"));
  check("remote leader not a name", b, "remote_leader: uav1", "remote_leader: \"uav 1\"",
        "dds.remote_leader", "\"uav 1\"", "the remote leader drone's name");
  check_rule({"remote leader without DDS", "enabled: true", "enabled: false", "dds.remote_leader",
              "remote_leader: uav1", "uav1", "needs dds.enabled: true"},
             b);
  check("daemon id too long", b, "daemon_id: lab-b", "daemon_id: " + std::string(40, 'b'),
        "dds.daemon_id", std::string(40, 'b'), "1-31 letters");
  check_rule({"a follower daemon id with a space", "follower_daemons: [lab-b]",
              "follower_daemons: [lab-b, \"lab c\"]", "dds.follower_daemons[1]",
              "follower_daemons: [lab-b, \"lab c\"]", "\"lab c\"", "must be a daemon_id"},
             kBase + kSection + "  follower_daemons: [lab-b]\n");
  check_rule({"nine follower daemons", "follower_daemons: [lab-b]",
              "follower_daemons: [b1, b2, b3, b4, b5, b6, b7, b8, b9]", "dds.follower_daemons",
              "follower_daemons: [b1", "[b1", "too many items: 9 (at most 8"},
             kBase + kSection + "  follower_daemons: [lab-b]\n");
  check_rule({"a follower daemon listed twice", "follower_daemons: [lab-b]",
              "follower_daemons: [lab-b, lab-c, lab-b]", "dds.follower_daemons[2]", "lab-c, lab-b]",
              "lab-b]", "daemon 'lab-b' is listed twice"},
             kBase + kSection + "  follower_daemons: [lab-b]\n");
  // A follower daemon's state carries at most kMaxDaemonDrones (16) drones: 17 is refused.
  std::string more;
  for (int k = 4; k <= 18; ++k)
    more += "  - {name: uav" + std::to_string(k) + ", ip: 127.0.0." + std::to_string(10 + k) +
            ", body_id: " + std::to_string(k) + "}\n";
  const std::string uav3 = "  - {name: uav3, ip: 127.0.0.13, body_id: 3}\n";
  const std::string b17 = edit(b, uav3, uav3 + more);
  check_rule({"a follower daemon with 17 drones", "remote_leader: uav1", "remote_leader: uav1",
              "drones", "drones:\n  - {name: uav2", "- {name: uav2",
              "a follower daemon (dds.remote_leader) flies at most 16 drones (got 17)"},
             b17);
  const LoadResult b16 = load_config_string(
      edit(b17, "  - {name: uav18, ip: 127.0.0.28, body_id: 18}\n", ""), "b16.yaml");
  CHECK(errors_at(b16, "drones").empty());  // 16: no drone-count error (formations lack slots)
  // The leader line names no drone and is not the remote leader: the old rule, unchanged.
  check_rule({"leader not a drone", "remote_leader: uav1", "remote_leader: uav1", "leader",
              "leader: uav7", "uav7", "leader must be one of the drones"},
             follower_daemon("leader: uav7\n"));
}

#else

TEST_CASE("dds section: a build without DDS refuses it, saying why") {
  const std::string text = kBase + kSection;
  const LoadResult r = load_config_string(text, "dds.yaml");
  REQUIRE_FALSE(r.ok());
  const Position want = position_of(text, "dds:", "dds");
  bool found = false;
  for (const auto& e : errors_at(r, "dds"))
    found = found || (e.line == want.line && e.column == want.column &&
                      e.message.find("built without DDS") != std::string::npos);
  CHECK(found);
}

#endif
