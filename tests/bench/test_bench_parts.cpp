// skein-bench's own parts that need no lab: the --pin parser, the lab config's pins (through the
// config's own rules), and the /proc readers behind the per-thread and sim CPU figures.
#include <catch2/catch.hpp>

#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "skein/bench/fleet_run.hpp"
#include "skein/bench/lab.hpp"
#include "skein/bench/proc_stats.hpp"
#include "skein/bench/sim_process.hpp"
#include "skein/bench/stats.hpp"
#include "skein/config/loader.hpp"
#include "skein/rt/realtime.hpp"

using namespace skein::bench;

TEST_CASE("the --pin option: loop and io CPUs, either left out, anything else refused with why") {
  int loop = 7, io = 7;
  std::string why;
  REQUIRE(parse_pin("loop=1,io=0", loop, io, why));
  CHECK(loop == 1);
  CHECK(io == 0);
  REQUIRE(parse_pin("io=1", loop, io, why));
  CHECK(loop == -1);
  CHECK(io == 1);
  REQUIRE(parse_pin("loop=-1,io=-1", loop, io, why));
  CHECK(loop == -1);
  CHECK(io == -1);
  for (const char* bad : {"", "loop", "loop=", "loop=x", "loop=1x", "loop=-2", "cpu=1",
                          "loop=1,loop=0", "loop=1,", "loop=1;io=0"}) {
    INFO(bad);
    why.clear();
    CHECK_FALSE(parse_pin(bad, loop, io, why));
    CHECK(why.rfind("--pin: ", 0) == 0);
  }
  CHECK_FALSE(parse_pin("loop=1,loop=0", loop, io, why));
  CHECK(why.find("twice") != std::string::npos);
}

TEST_CASE(
    "bench lab config: the pins become loop.cpu and io.cpu, a missing CPU is the config's "
    "error") {
  const auto plain = skein::config::load_config_string(lab_yaml(3, 50, false, false, "/tmp"), "l");
  INFO(skein::config::format_errors(plain.errors));
  REQUIRE(plain.ok());
  CHECK(plain.config->loop.cpu == -1);
  CHECK(plain.config->io.cpu == -1);
  const auto pinned =
      skein::config::load_config_string(lab_yaml(3, 50, true, true, "/tmp", 0, 0), "l");
  INFO(skein::config::format_errors(pinned.errors));
  REQUIRE(pinned.ok());
  CHECK(pinned.config->loop.cpu == 0);
  CHECK(pinned.config->io.cpu == 0);
  CHECK(pinned.config->loop.sched_fifo);
  const int missing = static_cast<int>(::sysconf(_SC_NPROCESSORS_CONF));
  const auto bad =
      skein::config::load_config_string(lab_yaml(3, 50, false, false, "/tmp", -1, missing), "l");
  REQUIRE_FALSE(bad.ok());
  CHECK(bad.errors.front().path == "io.cpu");
  CHECK(bad.errors.front().message.find("does not exist on this machine") != std::string::npos);
}

TEST_CASE("bench lab config: --nice becomes loop.nice, 0 leaves it out") {
  const auto plain = skein::config::load_config_string(lab_yaml(3, 50, false, true, "/tmp"), "l");
  INFO(skein::config::format_errors(plain.errors));
  REQUIRE(plain.ok());
  CHECK(plain.config->loop.nice == 0);
  CHECK(lab_yaml(3, 50, false, true, "/tmp").find("nice") == std::string::npos);
  const auto niced =
      skein::config::load_config_string(lab_yaml(3, 50, false, true, "/tmp", -1, -1, -10), "l");
  INFO(skein::config::format_errors(niced.errors));
  REQUIRE(niced.ok());
  CHECK(niced.config->loop.nice == -10);
}

TEST_CASE("bench lab config with the DDS bridge on (--dds on): its own domain, loopback only") {
  const std::string yaml =
      lab_yaml(3, 50, false, false, "/tmp") + dds_section(kBenchDdsDomain, "bench", nullptr);
  const auto r = skein::config::load_config_string(yaml, "l");
  INFO(skein::config::format_errors(r.errors));
#if SKEIN_WITH_DDS
  REQUIRE(r.ok());
  CHECK(r.config->dds.enabled);
  CHECK(r.config->dds.domain == kBenchDdsDomain);
  CHECK(r.config->dds.interface == "lo");
  CHECK(r.config->dds.peers == std::vector<std::string>{"127.0.0.1"});
  CHECK(r.config->dds.remote_leader.empty());
#else
  CHECK_FALSE(r.ok());  // a dds: section in a build without Cyclone is the config's error
#endif
}

TEST_CASE("proc readers: a named thread's name and CPU time, a process's CPU time") {
  std::atomic<bool> stop{false};
  std::atomic<long> tid{0};
  std::thread t([&] {
    tid.store(static_cast<long>(::gettid()));
    while (!stop.load()) std::this_thread::yield();
  });
  // Longer than the kernel's 15 characters: cut, not refused.
  REQUIRE(skein::rt::set_thread_name(t.native_handle(), "skein-test-thread-name") == 0);
  while (tid.load() == 0) std::this_thread::yield();
  CHECK(thread_name(tid.load()) == "skein-test-thre");
  CHECK(thread_ids().count(tid.load()) == 1);
  CHECK(thread_cpu_ns(tid.load()) > 0);
  // rt::pin_to_cpu (loop.cpu, io.cpu) as the kernel then lists the thread's CPUs.
  REQUIRE(skein::rt::pin_to_cpu(t.native_handle(), 0) == 0);
  CHECK(thread_cpus(tid.load()) == "0");
  CHECK(skein::rt::pin_to_cpu(t.native_handle(), -1) == EINVAL);
  CHECK(thread_cpus(tid.load()) == "0");  // a refused pin changes nothing
  stop.store(true);
  t.join();
  CHECK(thread_name(tid.load()).empty());  // gone
  CHECK(pid_cpu_s(static_cast<int>(::getpid())) >= 0);
  CHECK(pid_cpu_s(-5) == -1);
}

TEST_CASE("two-decimal figures print short in the JSON") {
  CHECK(nlohmann::json(r2(353.7199999)).dump() == "353.72");
  CHECK(nlohmann::json(r2(0.044)).dump() == "0.04");
  CHECK(r2(-1.005) == Approx(-1.0).margin(0.011));
}

TEST_CASE("the sim's stats reply: every figure read, anything else refused with why") {
  SimStats st;
  std::string why;
  REQUIRE(parse_sim_stats(
      "ok physics 1500 late 3 max_late_ms 5.3 mocap 1800 late 7 max_late_ms 12.5\n", st, why));
  CHECK(st.physics == 1500);
  CHECK(st.physics_late == 3);
  CHECK(st.physics_max_late_ms == Approx(5.3));
  CHECK(st.mocap == 1800);
  CHECK(st.mocap_late == 7);
  CHECK(st.mocap_max_late_ms == Approx(12.5));
  for (const char* bad : {"", "error unknown command", "ok physics 1500 late 3",
                          "ok physics 1500 late 3 max_late_ms 5.3 mocap 1800 late 7 max_late_ms "
                          "12.5 extra"}) {
    INFO(bad);
    why.clear();
    CHECK_FALSE(parse_sim_stats(bad, st, why));
    CHECK(why.find("not a skein-sim stats reply") != std::string::npos);
  }
}

TEST_CASE("timing.csv read back: a follower daemon's remote_capture_ns, 0 for an older file") {
  char tmpl[] = "/tmp/skein-bench-timing-XXXXXX";
  const int fd = ::mkstemp(tmpl);
  REQUIRE(fd >= 0);
  ::close(fd);
  {
    std::ofstream f(tmpl);
    f << "time,tick,lateness_us,compute_us,overrun,remote_capture_ns\n"
      << "1.020000,7,12.345,0.800,1,1000000123\n"
      << "1.040000,8,3.000,0.500,0\n"  // written before the column existed
      << "junk\n";
  }
  const Timing tm = read_timing(tmpl);
  ::unlink(tmpl);
  REQUIRE(tm.wakes.size() == 2);
  CHECK(tm.wakes[0] == 1'020'000'000);
  CHECK(tm.remote_capture[0] == 1'000'000'123);
  CHECK(tm.remote_capture[1] == 0);
  CHECK(tm.late[0] == Approx(12.345));
  CHECK(tm.overruns == 1);
}

TEST_CASE("stale ticks: a pose older than half a frame, by why (frame just after, none, other)") {
  using skein::bench::stale_ticks;
  const std::int64_t ms = 1'000'000, frame = 8 * ms;  // 125 Hz
  // Frames received at 0, 8, 16, 24 ms, then a stall to 60 ms; on the wire 50 us earlier, except
  // the 40 ms one, on the wire but received only at 42.9 ms (the receiver late).
  const std::vector<std::int64_t> rx{1 * ms, 9 * ms, 17 * ms, 25 * ms, 43 * ms, 61 * ms};
  std::vector<std::int64_t> wire;
  for (std::int64_t t : rx) wire.push_back(t - 50'000);
  wire[4] = 40 * ms;  // received 3 ms after it was on the wire
  const std::vector<std::int64_t> wakes{
      1 * ms + 200'000,   // fresh: not stale
      9 * ms + 4 * ms,    // 4 ms old = half a frame: not stale
      16 * ms + 900'000,  // 7.9 ms old, the frame on the wire 50 us later: just after
      41 * ms,            // 16 ms old > 1.5 frames: no frame
      42 * ms + 500'000,  // 17.5 ms old: no frame
      59 * ms,            // 16 ms old: no frame
      43 * ms + 6 * ms,   // 6 ms old, next frame 12 ms later: other
  };
  const nlohmann::json j = stale_ticks(rx, wire, wakes, frame);
  CHECK(j["n"] == 5);
  CHECK(j["frame_just_after"] == 1);
  CHECK(j["no_frame"] == 3);
  CHECK(j["other"] == 1);
  CHECK(stale_ticks({}, {}, wakes, frame)["n"] == 0);  // no frames at all: nothing to judge
}
