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
