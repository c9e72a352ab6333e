// The firmware suite: the real skein-sim with `sim.firmware: realistic`, driven from the wire by a
// raw UDP client as a Tello client would (127.0.0.1:9895 -> uav1 at 127.0.0.11:8889, state on
// 127.0.0.1:8890, faults on 127.0.0.1:9900). Fixed ports: runs under the skein_lab lock. Timing
// is asserted only as generous ranges measured from the wire.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <regex>
#include <set>
#include <string>
#include <thread>

#include "lab.hpp"
#include "proc.hpp"
#include "udp.hpp"

namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using skein::itest::Process;
using skein::itest::TempDir;
using skein::itest::Udp;

/// skein-sim on config/sim.yaml with the realistic firmware and the given sim.tello knobs
/// (`key: value` replacing that key's line), plus a client for uav1.
using Knobs = std::map<std::string, std::string>;

struct Firmware {
  TempDir dir;
  std::unique_ptr<Process> sim;
  Udp client{"127.0.0.1", 9895};
  explicit Firmware(Knobs knobs = {}) {
    knobs.emplace("garbage", "0.0");
    knobs.emplace("rapid_drop_p", "0.0");
    std::string yaml = skein::itest::slurp(std::string(SKEIN_SOURCE_DIR) + "/config/sim.yaml");
    REQUIRE(yaml.find("\n  firmware: realistic") != std::string::npos);
    for (const auto& [k, v] : knobs) {
      std::smatch m;
      const std::regex re("\n( +)" + k + ": [^ \n]+");
      REQUIRE(std::regex_search(yaml, m, re));
      yaml.replace(static_cast<std::size_t>(m.position(0)), static_cast<std::size_t>(m.length(0)),
                   "\n" + m[1].str() + k + ": " + v);
    }
    std::ofstream(dir / "sim.yaml") << yaml;
    sim = std::make_unique<Process>(
        std::vector<std::string>{std::string(SKEIN_BIN_DIR) + "/skein-sim", "--config",
                                 dir / "sim.yaml"},
        dir / "sim.out", dir / "sim.err");
    const bool ready = sim->wait_output("skein-sim ready", 30s);
    INFO(sim->err());
    REQUIRE(ready);
  }
  ~Firmware() {
    sim->signal(SIGTERM);
    sim->wait_exit(10s);
  }
  /// Sends a command to uav1 and waits for one reply (nothing within `timeout`: nullopt).
  std::optional<std::string> ask(const std::string& cmd, std::chrono::milliseconds timeout = 1s) {
    std::this_thread::sleep_for(150ms);  // keep the firmware's ~0.1 s between commands
    client.drain();
    client.send(cmd, "127.0.0.11", 8889);
    return client.recv(timeout);
  }
  std::string fault(const std::string& line) { return skein::itest::fault(line); }
};

bool matches(const std::optional<std::string>& r, const char* re) {
  return r && std::regex_match(*r, std::regex(re));
}

}  // namespace

TEST_CASE("firmware: every read answers in its format, emergency gets no reply") {
  Firmware fw;
  REQUIRE(fw.ask("command") == std::optional<std::string>("ok"));
  CHECK(fw.ask("speed?") == std::optional<std::string>("100.0"));
  CHECK(matches(fw.ask("time?"), R"(\d+s)"));
  CHECK(fw.ask("height?") == std::optional<std::string>("0dm"));
  CHECK(fw.ask("tof?") == std::optional<std::string>("100mm"));
  CHECK(matches(fw.ask("temp?"), R"(\d+~\d+C)"));
  CHECK(matches(fw.ask("baro?"), R"(-?\d+\.\d{6})"));
  CHECK(matches(fw.ask("attitude?"), R"(pitch:-?\d+;roll:-?\d+;yaw:-?\d+;)"));
  CHECK(matches(fw.ask("acceleration?"), R"(agx:-?\d+\.00;agy:-?\d+\.00;agz:-?\d+\.00;)"));
  CHECK(matches(fw.ask("battery?"), R"(\d+)"));
  CHECK(matches(fw.ask("wifi?"), R"(\d+)"));
  CHECK(fw.ask("sdk?") == std::optional<std::string>("30"));
  CHECK(matches(fw.ask("sn?"), R"(0TQZ\w+)"));
  CHECK(fw.ask("active?") == std::optional<std::string>("ok"));
  CHECK_FALSE(fw.ask("emergency", 1500ms).has_value());
  CHECK(matches(fw.ask("battery?"), R"(\d+)"));  // the next reply is the next command's
}

TEST_CASE("firmware: takeoff replies ok 5 to 7 s after the command, replies take tens of ms") {
  Firmware fw;
  REQUIRE(fw.ask("command") == std::optional<std::string>("ok"));
  const auto t0 = Clock::now();
  fw.client.send("battery?", "127.0.0.11", 8889);
  REQUIRE(fw.client.recv(1s).has_value());
  const double rtt = std::chrono::duration<double>(Clock::now() - t0).count();
  CHECK(rtt >= 0.010);  // latency 45 +- 5 ms (the sim's physics clock may catch up in a burst)
  CHECK(rtt <= 0.5);
  std::this_thread::sleep_for(200ms);
  const auto t1 = Clock::now();
  fw.client.send("takeoff", "127.0.0.11", 8889);
  const auto r = fw.client.recv(12s);
  const double dt = std::chrono::duration<double>(Clock::now() - t1).count();
  CHECK(r == std::optional<std::string>("ok"));
  CHECK(dt >= 4.5);
  CHECK(dt <= 8.5);
  CHECK(matches(fw.ask("height?"), R"([1-9]\d*dm)"));
}

TEST_CASE("firmware: reboot reboots: silent, then command is needed again") {
  Firmware fw(Knobs{{"reboot_silent_s", "2.0"}});
  Udp state("127.0.0.1", 8890);
  REQUIRE(fw.ask("command") == std::optional<std::string>("ok"));
  REQUIRE(state.recv(2s).has_value());
  CHECK_FALSE(fw.ask("reboot").has_value());
  state.drain();
  CHECK_FALSE(fw.ask("battery?").has_value());  // rebooting: silent
  CHECK_FALSE(state.recv(300ms).has_value());   // no state either
  std::this_thread::sleep_for(2s);
  CHECK_FALSE(fw.ask("battery?").has_value());  // up again, out of SDK mode: ignored
  CHECK(fw.ask("command") == std::optional<std::string>("ok"));
  CHECK(state.recv(2s).has_value());
}

TEST_CASE("firmware: a non-rc command right after another is dropped with the knob at 1") {
  Firmware fw(Knobs{{"rapid_drop_p", "1.0"}});
  REQUIRE(fw.ask("command") == std::optional<std::string>("ok"));
  std::this_thread::sleep_for(300ms);
  fw.client.send("battery?", "127.0.0.11", 8889);  // back to back: well inside the 0.1 s window
  fw.client.send("speed?", "127.0.0.11", 8889);
  const auto first = fw.client.recv(1s);
  REQUIRE(first.has_value());
  CHECK(matches(first, R"(\d+)"));                 // battery? answered
  CHECK_FALSE(fw.client.recv(800ms).has_value());  // speed? dropped
  CHECK(fw.ask("speed?") == std::optional<std::string>("100.0"));
}

TEST_CASE("firmware: port moves the state stream") {
  Firmware fw;
  Udp moved("127.0.0.1", 9897);
  REQUIRE(fw.ask("command") == std::optional<std::string>("ok"));
  CHECK(fw.ask("port 9897 11111") == std::optional<std::string>("ok"));
  moved.drain();
  const auto s = moved.recv(2s);
  REQUIRE(s.has_value());
  CHECK(s->find("agz:") != std::string::npos);
}

TEST_CASE("firmware: garbage and each error reply under its knob and as a scripted fault") {
  {
    Firmware fw(Knobs{{"garbage", "1.0"}});
    const auto r = fw.ask("command");
    REQUIRE(r.has_value());
    REQUIRE(r->size() == 1);
    const auto b = static_cast<unsigned char>((*r)[0]);
    CHECK((b == 0xCC || b == 0xFF));
  }
  const std::map<std::string, std::string> knobs = {{"error", "error"},
                                                    {"motor_stop", "error Motor stop"},
                                                    {"not_joystick", "error Not joystick"},
                                                    {"no_valid_imu", "error No valid imu"},
                                                    {"auto_land", "error Auto land"}};
  for (const auto& [knob, text] : knobs) {
    INFO(knob);
    Firmware fw(Knobs{{knob, "1.0"}});
    REQUIRE(fw.ask("command") == std::optional<std::string>("ok"));
    CHECK(fw.ask("takeoff") == std::optional<std::string>(text));
  }
  Firmware fw;
  REQUIRE(fw.ask("command") == std::optional<std::string>("ok"));
  for (const auto& [knob, text] : knobs) {
    REQUIRE(fw.fault("reply uav1 " + text) == "ok");
    CHECK(fw.ask("battery?") == std::optional<std::string>(text));
  }
  REQUIRE(fw.fault("reply uav1 garbage 2") == "ok");
  for (int k = 0; k < 2; ++k) {
    const auto r = fw.ask("battery?");
    REQUIRE(r.has_value());
    CHECK(r->size() == 1);
  }
  CHECK(matches(fw.ask("battery?"), R"(\d+)"));
  CHECK(fw.fault("reply uav1").find("error reply: expected") == 0);
}

TEST_CASE("firmware: the state string is noisy at rest") {
  Firmware fw;
  Udp state("127.0.0.1", 8890);
  REQUIRE(fw.ask("command") == std::optional<std::string>("ok"));
  std::set<std::string> agx, agy;
  for (int k = 0; k < 30; ++k) {
    const auto s = state.recv(1s);
    REQUIRE(s.has_value());
    std::smatch m;
    REQUIRE(std::regex_search(*s, m,
                              std::regex(R"(tof:(\d+);h:(\d+);.*agx:([-\d.]+);agy:([-\d.]+);)")));
    CHECK(m[1] == "10");
    CHECK(m[2] == "0");
    agx.insert(m[3]);
    agy.insert(m[4]);
  }
  CHECK(agx.size() > 3);
  CHECK(agy.size() > 3);
  CHECK_FALSE(agx.count("0.00") == agx.size());
}
