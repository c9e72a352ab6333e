// skein-bench smoke run: `--quick --json` produces every key of the issue-7 schema, with numbers
// where a run succeeded (a schema check, not a timing assertion: no figure is compared with a
// target here). The bench binds its own loopback ports (127.0.0.251:21510/21511, 127.0.0.1:
// 29889/28890, 127.0.0.11..:28889, 127.0.0.1:29900), hence integration (RESOURCE_LOCK).
#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "proc.hpp"

using nlohmann::json;

namespace {
void require_number_or_error(const json& entry, const char* key) {
  INFO(entry.dump());
  REQUIRE(entry.contains(key));
  if (!entry.contains("error")) CHECK(entry[key].is_number());
}
void require_stats(const json& s) {
  INFO(s.dump());
  REQUIRE(s.is_object());
  for (const char* k : {"p50", "p99", "max"}) {
    REQUIRE(s.contains(k));
    CHECK(s[k].is_number());
  }
}
}  // namespace

TEST_CASE("bench: --quick --json has every key of the schema") {
  const std::string bin = std::string(SKEIN_BIN_DIR) + "/skein-bench";
  REQUIRE(std::filesystem::exists(bin));  // build the skein-bench target first
  skein::itest::TempDir dir;
  const std::string out = dir / "bench.json";
  const std::string cmd =
      "'" + bin + "' --quick --seconds 1 --fleet-sizes 1,3 --latency-sizes 3,5,10 --json '" + out +
      "' > '" + (dir / "table.txt") + "' 2> '" + (dir / "err.txt") + "'";
  const int rc = std::system(cmd.c_str());
  INFO(skein::itest::slurp(dir / "err.txt"));
  REQUIRE(rc == 0);
  const json j = json::parse(skein::itest::slurp(out));

  REQUIRE(j.contains("parse_ns"));
  for (const char* k : {"natnet_per_body", "vrpn_per_message", "tello_state"}) {
    REQUIRE(j["parse_ns"].contains(k));
    CHECK(j["parse_ns"][k].get<double>() > 0);
  }

  REQUIRE(j["scale"].size() == 2);
  for (const auto& s : j["scale"]) {
    REQUIRE(s.contains("drones"));
    for (const char* k :
         {"tick_compute_us", "cpu_pct", "rss_mb", "allocs_per_tick", "loop_page_faults"})
      require_number_or_error(s, k);
  }
  CHECK(j["scale"][0]["drones"] == 1);
  CHECK(j["scale"][1]["drones"] == 3);
  CHECK_FALSE(j["scale"][1].contains("error"));  // 3 drones always fit

  // Three small fleets: the smoke run checks the schema, not the figures (the default sizes
  // 3,64,200 take the realistic firmware's takeoff each, minutes in all).
  REQUIRE(j["latency_us"].size() == 3);
  for (const auto& l : j["latency_us"]) {
    REQUIRE(l.contains("drones"));
    for (const char* k : {"p50", "p99", "max", "pose_age_p99_us"}) require_number_or_error(l, k);
  }

  // The floor: the same batch sizes as the latency rows, both ways, beside each latency row.
  REQUIRE(j["floor_us"].size() == 3);
  for (std::size_t i = 0; i < 3; ++i) {
    const json& f = j["floor_us"][i];
    CHECK(f["drones"] == j["latency_us"][i]["drones"]);
    REQUIRE_FALSE(f.contains("error"));
    for (const char* k : {"sendto_us", "sendmmsg_us"}) {
      require_stats(f[k]);
      CHECK(f[k]["min"].get<double>() > 0);
    }
    CHECK(f["send_errors"] == 0);
    if (!j["latency_us"][i].contains("error"))
      CHECK(j["latency_us"][i]["floor_ratio_p99"].is_number());
  }

  REQUIRE(j["loop"].size() == 6);  // 50/100/500 Hz x other/fifo
  for (const auto& e : j["loop"]) {
    for (const char* k :
         {"rate_hz", "policy", "lateness_us", "cyclictest_us", "ratio_p99", "overruns"})
      REQUIRE(e.contains(k));
    if (!e.contains("error")) require_stats(e["lateness_us"]);
    if (!e["cyclictest_us"].contains("error")) require_stats(e["cyclictest_us"]);
  }

  REQUIRE(j["targets"].is_array());
  CHECK_FALSE(j["targets"].empty());
  for (const auto& t : j["targets"]) {
    REQUIRE(t.contains("name"));
    REQUIRE(t.contains("pass"));
    CHECK(t["pass"].is_boolean());
  }
  // the table carries PASS/FAIL lines too
  const std::string table = skein::itest::slurp(dir / "table.txt");
  CHECK((table.find("PASS") != std::string::npos || table.find("FAIL") != std::string::npos));
}
