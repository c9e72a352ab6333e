// The send floor beside the latency rows (issue #18): the floor under a row's own conditions is
// measured and printed beside the bare one, and the FIFO targets are judged against it.
#include <catch2/catch.hpp>

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "skein/bench/sections.hpp"
#include "skein/bench/send_floor.hpp"

using namespace skein::bench;
using nlohmann::json;

namespace {
json row(int drones, const char* policy, double p99) {
  return {{"drones", drones}, {"policy", policy}, {"policy_granted", policy}, {"p99", p99}};
}
json floor_entry(int drones, double bare, double bare_fifo, double lab, double lab_fifo) {
  json f = {{"drones", drones},
            {"sendmmsg_us", {{"p99", bare}}},
            {"sendmmsg_fifo_us", {{"p99", bare_fifo}}}};
  if (lab > 0) f["sendmmsg_lab_us"] = {{"p99", lab}};
  if (lab_fifo > 0) f["sendmmsg_lab_fifo_us"] = {{"p99", lab_fifo}};
  return f;
}
}  // namespace

TEST_CASE("floor ratios: each row against its policy's floor, bare and under its conditions") {
  json out = {{"latency_us", json::array({row(200, "other", 1200), row(200, "fifo", 900)})},
              {"floor_us", json::array({floor_entry(200, 240, 200, 480, 450)})}};
  floor_ratios(out);
  const json& o = out["latency_us"][0];
  const json& f = out["latency_us"][1];
  CHECK(o["floor_ratio_p99"].get<double>() == Approx(5.0));      // 1200 / 240
  CHECK(o["floor_lab_ratio_p99"].get<double>() == Approx(2.5));  // 1200 / 480
  CHECK(f["floor_ratio_p99"].get<double>() == Approx(4.5));      // 900 / 200
  CHECK(f["floor_lab_ratio_p99"].get<double>() == Approx(2.0));  // 900 / 450
  CHECK(f["floor_sendmmsg_p99_us"].get<double>() == Approx(200));
  CHECK(f["floor_lab_sendmmsg_p99_us"].get<double>() == Approx(450));
  CHECK(f["floor_judged"] == "lab");

  SECTION("the FIFO target is judged against the floor under the row's conditions") {
    RunContext c;
    c.latency_sizes = {200};
    c.load_threads = 1;
    std::vector<Target> t;
    latency_targets(c, out, t);
    REQUIRE(t.size() == 1);
    CHECK(t[0].value == Approx(2.0));
    CHECK(t[0].pass);
    CHECK(t[0].name.find("receiver in epoll + sniffer") != std::string::npos);
  }
  SECTION("without the conditioned floor (e.g. not root) the bare one is judged, and says so") {
    json bare = {{"latency_us", json::array({row(200, "fifo", 900)})},
                 {"floor_us", json::array({floor_entry(200, 240, 200, 0, 0)})}};
    floor_ratios(bare);
    CHECK(bare["latency_us"][0]["floor_judged"] == "bare");
    CHECK(bare["latency_us"][0]["floor_lab_ratio_p99"].is_null());
    RunContext c;
    c.latency_sizes = {200};
    c.load_threads = 1;
    std::vector<Target> t;
    latency_targets(c, bare, t);
    REQUIRE(t.size() == 1);
    CHECK(t[0].value == Approx(4.5));
    CHECK_FALSE(t[0].pass);
    CHECK(t[0].name.find("bare floor") != std::string::npos);
  }
}

TEST_CASE("send floor with the sim's receiver: it reads every datagram of every batch") {
  // 127.3.x.y, kernel-chosen ports (the floor's own addresses); no sniffer (that needs root).
  const json f = send_floor(5, 4, 0, FloorLab{true, 0, false});
  REQUIRE_FALSE(f.contains("error"));
  CHECK(f["received"].get<std::uint64_t>() == 2u * 5u * 4u);  // sendto and sendmmsg batches
  CHECK(f["lab"]["receiver"] == "epoll, other");
  CHECK(f["lab"]["sniffer"] == false);
  CHECK(f["sendmmsg_us"]["p99"].get<double>() > 0);
  CHECK(f["send_errors"] == 0);
  const json bare = send_floor(5, 4);
  CHECK_FALSE(bare.contains("lab"));
  CHECK_FALSE(bare.contains("received"));
}

TEST_CASE("latency targets: the floor ratio is judged at 200 and 1000 drones only") {
  // Issue #18 names the FIFO floor-ratio target "at 200 and at 1000 drones"; a 3-drone (or any
  // other size's) FIFO row is a figure, not a target, even when it is the run's only size.
  for (const int n : {1, 3, 10, 199, 200, 201, 500, 1000, 1024})
    CHECK(floor_target_size(n) == (n == 200 || n == 1000));
  json out = {
      {"latency_us", json::array({row(3, "other", 400), row(3, "fifo", 930), row(200, "fifo", 900),
                                  row(500, "fifo", 5000), row(1000, "fifo", 3000)})},
      {"floor_us",
       json::array({floor_entry(3, 40, 30, 50, 300), floor_entry(200, 240, 200, 480, 450),
                    floor_entry(500, 600, 500, 1000, 1000),
                    floor_entry(1000, 2000, 1800, 2000, 2000)})}};
  floor_ratios(out);
  CHECK(out["latency_us"][1]["floor_lab_ratio_p99"].get<double>() == Approx(3.1));  // a figure
  auto named = [](const std::vector<Target>& t, const std::string& what) {
    int k = 0;
    for (const auto& g : t) k += g.name.find(what) != std::string::npos ? 1 : 0;
    return k;
  };
  for (const std::vector<int>& sizes : {std::vector<int>{3}, std::vector<int>{3, 200, 500, 1000}}) {
    RunContext c;
    c.latency_sizes = sizes;
    c.load_threads = 1;
    std::vector<Target> t;
    latency_targets(c, out, t);
    CHECK(named(t, "3 drones, fifo") == 0);
    CHECK(named(t, "500 drones") == 0);
    CHECK(named(t, "3 drones, other") == 1);  // the 3-drone target is the 1 ms one, OTHER
    CHECK(named(t, "200 drones, fifo") == 1);
    CHECK(named(t, "1000 drones, fifo") == 1);
    for (const auto& g : t) {
      if (g.name.find("200 drones, fifo") != std::string::npos) CHECK(g.pass);   // 2.0
      if (g.name.find("1000 drones, fifo") != std::string::npos) CHECK(g.pass);  // 1.5
      if (g.name.find("3 drones, other") != std::string::npos) CHECK(g.pass);    // 400 us
    }
  }
}
