// skein-bench smoke run: `--quick --json` produces every key of the issue-7 and issue-18 schema
// (per-thread costs, the sim's CPU, the load beside each row, the latency rows under SCHED_OTHER
// and SCHED_FIFO, --load and --pin reaching the runs), with numbers where a run succeeded (a
// schema check, not a timing assertion: no figure is compared with a target here). The bench binds
// its own loopback ports (127.0.0.251:21510/21511, 127.0.0.1: 29889/28890, 127.0.0.11..:28889,
// 127.0.0.1:29900; the remote section's daemon B 127.0.0.3 and DDS domain 44), hence integration
// (RESOURCE_LOCK).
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
/// The machine's load around one measurement, beside every row.
void require_machine(const json& entry) {
  INFO(entry.dump());
  REQUIRE(entry.contains("machine"));
  const json& m = entry["machine"];
  CHECK(m["loadavg_start"].is_string());
  CHECK(m["loadavg_end"].is_string());
  CHECK(m["steal_pct"].is_number());
}
/// A fleet run's costs: each daemon thread's CPU per tick and share of a core, the sim's apart,
/// and the pins the bench asked for (--pin loop=0,io=0).
void require_costs(const json& entry) {
  INFO(entry.dump());
  if (entry.contains("error")) return;
  REQUIRE(entry["threads"].is_object());
  for (const char* t : {"skein-mocap", "skein-loop", "skein-io", "skein-log"}) {
    INFO(t);
    REQUIRE(entry["threads"].contains(t));
    CHECK(entry["threads"][t]["us_per_tick"].is_number());
    CHECK(entry["threads"][t]["cpu_pct"].is_number());
  }
  CHECK_FALSE(entry["threads"].contains("skein-bench"));  // the bench's own main thread
  CHECK(entry["threads"]["skein-loop"]["us_per_tick"].get<double>() > 0);
  CHECK(entry["daemon_threads_cpu_pct"].is_number());
  CHECK(entry["sim_cpu_pct"].is_number());
  CHECK(entry["sim_cpu_pct"].get<double>() > 0);  // the sim ran: 3-5 drones and the mocap server
  REQUIRE(entry.contains("sim_on_time"));         // the sim's own on-time ticks over the window
  INFO(entry.value("sim_on_time_note", std::string()));
  REQUIRE(entry["sim_on_time"].is_object());
  CHECK(entry["sim_on_time"]["physics_ticks"].get<long>() > 0);
  CHECK(entry["sim_on_time"]["mocap_frames"].get<long>() > 0);
  CHECK(entry["sim_on_time"]["physics_late"].get<long>() <=
        entry["sim_on_time"]["physics_ticks"].get<long>());
  CHECK(entry["loop_cpu_pinned"] == 0);
  CHECK(entry["io_cpu_pinned"] == 0);
  // --pin loop=0,io=0 reached the threads (their allowed CPUs, as the kernel lists them).
  CHECK(entry["threads"]["skein-loop"]["cpus"] == "0");
  CHECK(entry["threads"]["skein-io"]["cpus"] == "0");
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
      "'" + bin +
      "' --quick --seconds 1 --fleet-sizes 1,3 --latency-sizes 3,5 --load 1 --pin loop=0,io=0 "
      "--json '" +
      out + "' > '" + (dir / "table.txt") + "' 2> '" + (dir / "err.txt") + "'";
  const int rc = std::system(cmd.c_str());
  INFO(skein::itest::slurp(dir / "err.txt"));
  REQUIRE(rc == 0);
  const json j = json::parse(skein::itest::slurp(out));
  CHECK(j["load_threads"] == 1);
  CHECK(j["pin"]["loop_cpu"] == 0);
  CHECK(j["pin"]["io_cpu"] == 0);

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
    require_machine(s);
    require_costs(s);
  }
  CHECK(j["scale"][0]["drones"] == 1);
  CHECK(j["scale"][1]["drones"] == 3);
  CHECK_FALSE(j["scale"][1].contains("error"));  // 3 drones always fit

  // Two small fleets, each under SCHED_OTHER then SCHED_FIFO: the smoke run checks the schema,
  // not the figures (the default sizes 3,64,200 take the realistic firmware's takeoff each,
  // minutes in all).
  REQUIRE(j["latency_us"].size() == 4);
  for (std::size_t i = 0; i < 4; ++i) {
    const json& l = j["latency_us"][i];
    INFO(l.dump());
    CHECK(l["drones"] == (i < 2 ? 3 : 5));
    CHECK(l["policy"] == (i % 2 == 0 ? "other" : "fifo"));
    for (const char* k : {"p50", "p99", "max", "pose_age_p99_us"}) require_number_or_error(l, k);
    require_machine(l);
    require_costs(l);
    if (l.contains("error")) continue;
    // A SCHED_FIFO row the kernel refused says so (never a silent fallback).
    if (l["policy"] == "fifo" && l["policy_granted"] != "fifo") CHECK(l["note"].is_string());
    if (l["policy"] == "other") CHECK(l["policy_granted"] == "other");
    // The frame -> rc path in stages (issue #18), each with its figures.
    REQUIRE(l["stages_us"].is_object());
    for (const char* k : {"frame_to_rx", "rx_to_wake", "wake_to_first_rc", "first_to_last_rc"}) {
      INFO(k);
      require_stats(l["stages_us"][k]);
    }
    // A granted FIFO row has the whole chain real-time, and the sim below it (the lab is not the
    // thing measured); the flight-log writer stays SCHED_OTHER. An OTHER row has none of it.
    const bool rt = l["policy_granted"] == "fifo";
    CHECK(l["sim_policy"] == (rt ? "fifo" : "other"));
    CHECK(l["threads"]["skein-loop"]["policy"] == (rt ? "fifo 80" : "other"));
    CHECK(l["threads"]["skein-mocap"]["policy"] == (rt ? "fifo 81" : "other"));
    CHECK(l["threads"]["skein-io"]["policy"] == (rt ? "fifo 79" : "other"));
    CHECK(l["threads"]["skein-log"]["policy"] == "other");
  }

  // The floor: the same batch sizes as the latency rows, both ways, beside each latency row.
  REQUIRE(j["floor_us"].size() == 2);
  for (std::size_t i = 0; i < 2; ++i) {
    const json& f = j["floor_us"][i];
    CHECK(f["drones"] == j["latency_us"][2 * i]["drones"]);
    REQUIRE_FALSE(f.contains("error"));
    for (const char* k : {"sendto_us", "sendmmsg_us", "sendmmsg_fifo_us"}) {
      require_stats(f[k]);
      CHECK(f[k]["min"].get<double>() > 0);
    }
    CHECK(f["send_errors"] == 0);
    require_machine(f);
    // Beside the bare floors, the same batch under a row's conditions (the sim's receiver in
    // epoll at the sim's policy, the sniffer on lo): the FIFO targets are judged against it.
    REQUIRE_FALSE(f.contains("lab_error"));
    for (const char* k : {"sendmmsg_lab_us", "sendmmsg_lab_fifo_us"}) {
      require_stats(f[k]);
      CHECK(f[k]["min"].get<double>() > 0);
    }
    CHECK(f["lab_conditions"]["receiver"] == "epoll, other");
    CHECK(f["lab_conditions"]["sniffer"] == true);
    CHECK(f["lab_fifo_conditions"]["sniffer"] == true);
    for (std::size_t p = 0; p < 2; ++p)
      if (!j["latency_us"][2 * i + p].contains("error")) {
        const json& l = j["latency_us"][2 * i + p];
        CHECK(l["floor_ratio_p99"].is_number());
        CHECK(l["floor_lab_ratio_p99"].is_number());
        CHECK(l["floor_judged"] == "lab");
      }
  }

  REQUIRE(j["loop"].size() == 6);  // 50/100/500 Hz x other/fifo
  for (const auto& e : j["loop"]) {
    for (const char* k :
         {"rate_hz", "policy", "lateness_us", "cyclictest_us", "ratio_p99", "overruns"})
      REQUIRE(e.contains(k));
    if (!e.contains("error")) require_stats(e["lateness_us"]);
    if (!e["cyclictest_us"].contains("error")) require_stats(e["cyclictest_us"]);
    require_machine(e);
    // Like for like (issue 18): cyclictest ran inside the loop child's window, in slices.
    CHECK(e["method"].get<std::string>().find("interleaved") == 0);
    CHECK(e["slice_s"].get<double>() > 0);
    if (!e.contains("error") && !e["cyclictest_us"].contains("error")) {
      CHECK(e["cyclictest_us"]["runs"].get<long>() > 0);
      CHECK(e["lateness_us"]["n"].get<long>() > 0);
      require_stats(e["lateness_beside_cyclictest_us"]);
      // The verdict from the p99s' intervals (issue 18: no coin flip on ~300 ticks).
      const std::string v = e["verdict"].get<std::string>();
      CHECK((v == "PASS" || v == "FAIL" || v == "UNDECIDED"));
      CHECK(e["ratio_p99_interval"]["verdict"] == v);
      CHECK(e["lateness_p99_interval_us"]["n"] == e["lateness_us"]["n"]);
      CHECK(e["cyclictest_us"]["p99_interval_us"]["upper"].is_number());
      CHECK(e["seconds"] == 1);  // --quick: --loop-seconds is --seconds
    }
  }

  // The remote section (issue 15): two daemons on DDS, B's rc minus the capture stamp of the
  // leader sample its tick flew by; built with Cyclone DDS only.
  REQUIRE(j.contains("remote_leader"));
  const json& rl = j["remote_leader"];
  INFO(rl.dump());
  require_machine(rl);
  CHECK(rl["interval"].is_string());
#if SKEIN_WITH_DDS
  REQUIRE_FALSE(rl.contains("error"));
  require_stats(rl["capture_to_b_rc_us"]);
  require_stats(rl["frame_wire_to_b_rc_us"]);
  require_stats(rl["stages_us"]["capture_to_b_wake"]);
  require_stats(rl["stages_us"]["b_wake_to_rc"]);
  CHECK(rl["b_rc_datagrams"].get<long>() > 0);
  // Every rc of B's flying drones came from a tick that had A's leader sample, and the sample
  // is older than the rc it caused (one CLOCK_MONOTONIC).
  CHECK(rl["b_rc_without_sample"] == 0);
  // The share probe in B's process: the shares' age at A's send and capture -> read at B.
  REQUIRE_FALSE(rl["share"].contains("error"));
  require_stats(rl["share"]["age_at_a_send_us"]);
  require_stats(rl["share"]["capture_to_share_at_b_us"]);
  CHECK(rl["share"]["capture_to_share_at_b_us"]["n"].get<long>() > 0);
  CHECK(rl["capture_to_b_rc_us"]["p50"].get<double>() > 0);
  CHECK(rl["capture_to_b_rc_us"]["p50"].get<double>() <=
        rl["capture_to_b_rc_us"]["max"].get<double>());
#else
  CHECK(rl["error"] == "built without Cyclone DDS");
#endif

  REQUIRE(j["targets"].is_array());
  CHECK_FALSE(j["targets"].empty());
  int loaded = 0;
  for (const auto& t : j["targets"]) {
    REQUIRE(t.contains("name"));
    REQUIRE(t.contains("pass"));
    CHECK(t["pass"].is_boolean());
    const std::string name = t["name"].get<std::string>();
    if (name.find("--load 1") != std::string::npos) ++loaded;
    CHECK(name.find("idle") == std::string::npos);  // the idle target is for --load 0 runs
    // The floor ratio is a target at 200 and 1000 drones only (issue 18); this run flies 3 and 5.
    CHECK(name.find("floor p99") == std::string::npos);
  }
  // The issue-18 latency target of this --load 1 run: 3 drones under OTHER (<= 1 ms).
  CHECK(loaded == 1);
  // the table carries PASS/FAIL lines too
  const std::string table = skein::itest::slurp(dir / "table.txt");
  CHECK((table.find("PASS") != std::string::npos || table.find("FAIL") != std::string::npos));
  CHECK(table.find("threads (CPU us per tick") != std::string::npos);
  CHECK(table.find("--load 1") != std::string::npos);
}
