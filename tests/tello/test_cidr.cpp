// tello/cidr.hpp: the discovery sweep's subnets.
#include <catch2/catch.hpp>

#include "skein/tello/cidr.hpp"

using namespace skein::tello;

TEST_CASE("cidr: a /24 is its 254 hosts, in order, without network and broadcast") {
  std::string error;
  const auto s = parse_cidr("127.0.0.0/24", error);
  REQUIRE(s);
  const auto hosts = subnet_hosts(*s);
  REQUIRE(hosts.size() == 254);
  CHECK(ipv4_text(hosts.front()) == "127.0.0.1");
  CHECK(ipv4_text(hosts.back()) == "127.0.0.254");
  CHECK(in_subnet(*s, *parse_ipv4("127.0.0.77")));
  CHECK_FALSE(in_subnet(*s, *parse_ipv4("127.0.1.77")));
}

TEST_CASE("cidr: small prefixes") {
  std::string error;
  CHECK(subnet_hosts(*parse_cidr("192.168.10.1/32", error)) ==
        std::vector<std::uint32_t>{*parse_ipv4("192.168.10.1")});
  CHECK(subnet_hosts(*parse_cidr("10.0.0.0/31", error)).size() == 2);
  CHECK(subnet_hosts(*parse_cidr("10.0.0.0/30", error)).size() == 2);
  CHECK(subnet_hosts(*parse_cidr("10.0.0.0/22", error)).size() == 1022);
}

TEST_CASE("cidr: bad subnets are refused with the reason") {
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"127.0.0.0", "expected a.b.c.d/prefix"},     {"127.0.0/24", "is not an IPv4 address"},
      {"127.0.0.256/32", "is not an IPv4 address"}, {"127.0.0.0/", "prefix must be a number"},
      {"127.0.0.0/33", "prefix must be a number"},  {"127.0.0.0/2x", "prefix must be a number"},
      {"10.0.0.0/16", "too large to sweep"},        {"10.0.0.1/24", "did you mean 10.0.0.0/24"},
      {"010.0.0.0/24", "is not an IPv4 address"},
  };
  for (const auto& [text, why] : bad) {
    INFO(text);
    std::string error;
    CHECK_FALSE(parse_cidr(text, error));
    CHECK_THAT(error, Catch::Contains(why));
  }
}

TEST_CASE("cidr: ipv4 text round trip") {
  for (const char* a : {"0.0.0.0", "127.0.0.1", "192.168.10.1", "255.255.255.255"})
    CHECK(ipv4_text(*parse_ipv4(a)) == a);
  CHECK_FALSE(parse_ipv4("1.2.3"));
  CHECK_FALSE(parse_ipv4("1.2.3.4.5"));
  CHECK_FALSE(parse_ipv4("1.2.3.4 "));
}
