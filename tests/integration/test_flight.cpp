// End to end: the real skein-sim and skeind processes on loopback, commanded with skeinctl,
// checked against the sim's ground-truth CSV. Bounded waits only; the bounds are generous and
// nothing asserts how fast anything happens (except that the watchdog goes quiet while the loop
// is deliberately stalled for 3 s, which is the behaviour under test).
//
// Addresses: the sim's lab (drones 127.0.0.11..13:8889, mocap 127.0.0.2, daemon 127.0.0.1:9889
// and :8890) from config/sim.yaml; control socket, flight logs, ground truth and the sd_notify
// socket live in a temp directory per test.
#include <catch2/catch.hpp>

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <memory>

#include "lab.hpp"

using namespace std::chrono_literals;
using skein::itest::Process;
using skein::itest::TempDir;
using skein::itest::wait_until;

namespace {

using skein::itest::kBin;
using skein::itest::Lab;

void fly_mission(const std::string& protocol) {
  Lab lab(protocol);
  INFO("skeind log:\n" << lab.daemon->err());
  REQUIRE(lab.ctl("start") == 0);
  REQUIRE(lab.wait_state("flying", 60s));
  const std::string first = lab.cfg.default_formation;
  double err = 1e9;
  wait_until([&] { return (err = lab.slot_error(first)) < 0.25; }, 20s, 500ms);
  INFO("slot error in " << first << ": " << err);
  CHECK(err < 0.25);

  REQUIRE(lab.ctl("formation column") == 0);
  INFO(lab.last_ctl);
  CHECK(lab.last_ctl.find("switching to column") != std::string::npos);
  REQUIRE(lab.wait_state("flying", 30s));
  wait_until([&] { return (err = lab.slot_error("column")) < 0.25; }, 20s, 500ms);
  INFO("slot error in column: " << err);
  CHECK(err < 0.25);
  CHECK(lab.status()["formation"] == "column");

  // a refused request changes nothing
  CHECK(lab.ctl("formation nosuch") == 1);
  CHECK(lab.last_ctl.find("unknown formation") != std::string::npos);
  CHECK(lab.state() == "flying");

  REQUIRE(lab.ctl("stop") == 0);
  REQUIRE(lab.wait_state("idle", 60s));
  CHECK(wait_until([&] { return lab.all_landed_in_gt(); }, 15s));
  const double sep = lab.min_separation();
  INFO("min separation over the flight: " << sep);
  CHECK(sep > 0.35);  // configured 0.5 m; loose for tracking lag
  // the flight log exists
  CHECK(skein::itest::run("ls '" + (lab.dir / "flights") + "'/*/ticks.csv").first == 0);
}

}  // namespace

TEST_CASE("flight: NatNet lab - take off, form the triangle, switch to the column, land") {
  fly_mission("natnet");
}

TEST_CASE("flight: VRPN lab - take off, form the triangle, switch to the column, land") {
  fly_mission("vrpn");
}

TEST_CASE("flight: SIGTERM mid-flight lands every drone, then skeind exits 0") {
  Lab lab("natnet");
  REQUIRE(lab.ctl("start") == 0);
  REQUIRE(lab.wait_state("flying", 60s));
  REQUIRE(wait_until([&] { return lab.any_airborne_in_gt(); }, 10s));
  lab.daemon->signal(SIGTERM);
  const int rc = lab.daemon->wait_exit(90s);
  INFO(lab.daemon->err());
  CHECK(rc == 0);
  CHECK(lab.daemon->err().find("landing every drone") != std::string::npos);
  CHECK(wait_until([&] { return lab.all_landed_in_gt(); }, 15s));
}

namespace {
/// The sd_notify end of systemd: a datagram socket collecting messages with arrival times.
struct NotifySink {
  int fd = -1;
  std::string path;
  std::vector<std::pair<double, std::string>> msgs;
  std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
  explicit NotifySink(const std::string& p) : path(p) {
    fd = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::snprintf(a.sun_path, sizeof a.sun_path, "%s", p.c_str());
    REQUIRE(bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0);
  }
  ~NotifySink() {
    if (fd >= 0) close(fd);
  }
  double now() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  void collect(std::chrono::milliseconds d) {
    const double end = now() + std::chrono::duration<double>(d).count();
    while (now() < end) {
      pollfd p{fd, POLLIN, 0};
      if (poll(&p, 1, 50) <= 0) continue;
      char buf[512];
      const ssize_t n = recv(fd, buf, sizeof buf, 0);
      if (n > 0) msgs.emplace_back(now(), std::string(buf, static_cast<std::size_t>(n)));
    }
  }
  bool seen(const std::string& prefix) const {
    for (const auto& [t, m] : msgs)
      if (m.find(prefix) != std::string::npos) return true;
    return false;
  }
  std::vector<double> times(const std::string& prefix, double from) const {
    std::vector<double> v;
    for (const auto& [t, m] : msgs)
      if (t >= from && m.find(prefix) != std::string::npos) v.push_back(t);
    return v;
  }
};
}  // namespace

TEST_CASE(
    "flight: sd_notify READY, STATUS, WATCHDOG, the watchdog goes quiet while the loop stalls") {
  // The stall trick: skeind --debug-allow-stall makes SIGUSR1 put the loop thread to sleep for
  // 3 s at its next tick; its heartbeat stops, so the main thread must stop sending WATCHDOG=1
  // (WATCHDOG_USEC=1 s: pings every 0.5 s, none once the heartbeat is 0.25 s old).
  TempDir nd;
  NotifySink sink(nd / "notify.sock");
  Lab lab("natnet", {{"NOTIFY_SOCKET", sink.path}, {"WATCHDOG_USEC", "1000000"}}, true, false);
  sink.collect(3000ms);
  CHECK(sink.seen("READY=1"));
  CHECK(sink.seen("STATUS=fleet idle"));
  CHECK(sink.times("WATCHDOG=1", 0).size() >= 2);

  const double stall_at = sink.now();
  lab.daemon->signal(SIGUSR1);
  sink.collect(6000ms);
  const auto pings = sink.times("WATCHDOG=1", stall_at);
  double gap = 0, prev = stall_at;
  for (double t : pings) {
    gap = std::max(gap, t - prev);
    prev = t;
  }
  INFO("longest WATCHDOG gap after the stall request: " << gap << " s");
  CHECK(gap > 1.5);       // quiet while stalled
  CHECK(!pings.empty());  // ... and back afterwards
  CHECK(pings.back() > stall_at + 3.0);

  lab.daemon->signal(SIGTERM);
  CHECK(lab.daemon->wait_exit(30s) == 0);
  sink.collect(200ms);
  CHECK(sink.seen("STOPPING=1"));
}

TEST_CASE("flight: skeind --check-config exits 0 for the lab file, 1 with file:line:col errors") {
  TempDir dir;
  const std::string good = std::string(SKEIN_SOURCE_DIR) + "/config/sim.yaml";
  auto [rc, out] = skein::itest::run(kBin + "/skeind --check-config '" + good + "' 2>&1");
  INFO(out);
  CHECK(rc == 0);
  std::string yaml = skein::itest::slurp(good);
  const auto p = yaml.find("rate_hz: 50");
  REQUIRE(p != std::string::npos);
  yaml.replace(p, 11, "rate_hz: fast");
  const int line = 1 + static_cast<int>(std::count(yaml.begin(), yaml.begin() + p, '\n'));
  const std::string bad = dir / "bad.yaml";
  std::ofstream(bad) << yaml;
  auto [rc2, out2] = skein::itest::run(kBin + "/skeind --check-config '" + bad + "' 2>&1");
  INFO(out2);
  CHECK(rc2 == 1);
  CHECK(out2.find(bad + ":" + std::to_string(line) + ":") != std::string::npos);
  CHECK(out2.find("loop.rate_hz") != std::string::npos);
}
