// FleetIo over real loopback sockets with two fake drones (plain UDP sockets).
// Addresses/ports used only by this test: drones 127.0.0.71 and 127.0.0.72 on UDP 31889, a
// stranger at 127.0.0.79; the daemon side on 127.0.0.1:31900 (commands) and 127.0.0.1:31890
// (state); the bad-input test uses 127.0.0.1:31901 and :31891; the one-sendmmsg test 127.0.45.x,
// the rc_ready() test 127.0.47.x (daemon side .1, drones .11-.18). Waits are bounded polls (up to 5
// s), never timing assertions.
#include <catch2/catch.hpp>

#include <atomic>
#include <boost/asio.hpp>
#include <cerrno>
#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "fleet_io_test.hpp"
#include "skein/tello/fleet_io.hpp"

using namespace skein;
using boost::asio::ip::udp;
using test::kCmdLocalPort;
using test::kDronePort;
using test::kStatePort;
using test::wait_for;

namespace {

/// A drone: a UDP socket at <ip>:31889 (receives commands, replies and sends state: FleetIo takes
/// a drone's datagrams only from ip:drone_port); `state` (<ip>:ephemeral) is unused.
struct FakeDrone {
  boost::asio::io_context io;
  udp::socket cmd{io};
  udp::socket state{io};
  udp::endpoint daemon;  // who sent the last command

  explicit FakeDrone(const std::string& ip) {
    const auto addr = boost::asio::ip::make_address_v4(ip);
    cmd.open(udp::v4());
    cmd.bind(udp::endpoint(addr, kDronePort));
    cmd.non_blocking(true);
    state.open(udp::v4());
    state.bind(udp::endpoint(addr, 0));
  }
  /// The next datagram, if one arrives within the bounded wait.
  std::optional<std::string> receive() {
    char buf[2048];
    std::optional<std::string> got;
    wait_for([&] {
      boost::system::error_code ec;
      const std::size_t n = cmd.receive_from(boost::asio::buffer(buf), daemon, 0, ec);
      if (ec) return false;
      got = std::string(buf, n);
      return true;
    });
    return got;
  }
  /// Receives until `want` arrives (skipping e.g. keepalives); false after the bounded wait.
  bool expect(const std::string& want) {
    for (int i = 0; i < 50; ++i) {
      auto d = receive();
      if (!d) return false;
      if (*d == want) return true;
    }
    return false;
  }
  void reply(const std::string& text) { cmd.send_to(boost::asio::buffer(text), daemon); }
  void send_state(const std::string& text) {  // from <ip>:31889, as a real Tello (fleet_io.hpp)
    cmd.send_to(boost::asio::buffer(text),
                udp::endpoint(boost::asio::ip::make_address_v4("127.0.0.1"), kStatePort));
  }
};

// `n` fake drones on <net>.11, .12, ... named uav1, uav2, ... (their addresses for FleetIo).
struct DroneSet {
  std::vector<std::unique_ptr<FakeDrone>> drones;
  std::vector<tello::DroneAddress> addresses;
  DroneSet(const std::string& net, int n) {
    for (int i = 0; i < n; ++i) {
      const std::string ip = net + "." + std::to_string(11 + i);
      drones.push_back(std::make_unique<FakeDrone>(ip));
      addresses.push_back({"uav" + std::to_string(i + 1), ip, ""});
    }
  }
  // Every drone answers the SDK handshake; true once every link is ok.
  bool handshake(const tello::FleetIo& fleet) {
    for (auto& d : drones) {
      if (!d->expect("command")) return false;
      d->reply("ok");
    }
    return wait_for([&] {
      for (std::size_t i = 0; i < drones.size(); ++i)
        if (fleet.telemetry(i).link != tello::LinkState::ok) return false;
      return true;
    });
  }
};

tello::FleetOptions test_config() {
  return test::fleet_test_config("127.0.0.1");
}

std::vector<tello::DroneAddress> two_drones() {
  return {{"uav1", "127.0.0.71", ""}, {"uav2", "127.0.0.72", ""}};
}

}  // namespace

TEST_CASE("fleet_io: handshake, rc after notify, replies and state dispatched by source IP") {
  FakeDrone d1("127.0.0.71"), d2("127.0.0.72");
  tello::FleetIo fleet(two_drones(), test_config());
  CHECK(fleet.pin_thread(0) == ESRCH);  // io.cpu: no I/O thread yet
  fleet.start();
  // io.cpu: CPU 0 exists everywhere; a CPU out of range is the kernel's EINVAL (skeind warns and
  // flies on unpinned).
  CHECK(fleet.pin_thread(0) == 0);
  CHECK(fleet.pin_thread(-1) == EINVAL);

  REQUIRE(d1.expect("command"));
  REQUIRE(d2.expect("command"));
  CHECK(d1.daemon.port() == kCmdLocalPort);  // one fixed local port for every drone
  CHECK(d2.daemon.port() == kCmdLocalPort);
  d1.reply("ok");
  REQUIRE(wait_for([&] { return fleet.telemetry(0).link == tello::LinkState::ok; }));
  CHECK_FALSE(fleet.telemetry(1).sdk_mode);  // uav2's handshake is not answered yet
  d2.reply("ok");
  REQUIRE(wait_for([&] { return fleet.telemetry(1).sdk_mode; }));

  // rc: published by the "loop" (this thread), sent after notify(), only to the drone asked.
  fleet.set_rc(1, tello::RcCommand{{10, -20, 30, -40}, true});
  fleet.notify();
  REQUIRE(d2.expect("rc 10 -20 30 -40"));
  fleet.set_rc(0, tello::RcCommand{{0, 0, 0, 0}, false});  // stream off: nothing goes out
  fleet.set_rc(0, tello::RcCommand{{5, 5, 5, 5}, true});
  fleet.notify();
  REQUIRE(d1.expect("rc 5 5 5 5"));

  // The notified tick is told back once its rc batch is out, to the hook once per tick (issue
  // 15: the DDS bridge writes the leader share then); a removed hook is not called again.
  struct Hook final : tello::RcSentHook {
    std::atomic<int> n{0};
    void rc_sent() noexcept override { n.fetch_add(1); }
  } hook;
  fleet.set_rc_sent_hook(&hook);
  fleet.set_rc(1, tello::RcCommand{{1, 2, 3, 4}, true});
  fleet.notify(12345);
  REQUIRE(d2.expect("rc 1 2 3 4"));
  REQUIRE(wait_for([&] { return fleet.rc_sent_tick_ns() == 12345 && hook.n.load() == 1; }));
  fleet.notify(12345);  // the same tick again (nothing changed): not told twice
  fleet.set_rc(1, tello::RcCommand{{4, 3, 2, 1}, true});
  fleet.notify(23456);
  REQUIRE(d2.expect("rc 4 3 2 1"));
  REQUIRE(wait_for([&] { return fleet.rc_sent_tick_ns() == 23456 && hook.n.load() >= 2; }));
  CHECK(hook.n.load() == 2);
  fleet.set_rc_sent_hook(nullptr);
  fleet.set_rc(1, tello::RcCommand{{5, 6, 7, 8}, true});
  fleet.notify(34567);
  REQUIRE(d2.expect("rc 5 6 7 8"));
  REQUIRE(wait_for([&] { return fleet.rc_sent_tick_ns() == 34567; }));
  CHECK(hook.n.load() == 2);

  // State by source IP.
  d2.send_state(
      "mid:-1;x:0;y:0;z:0;mpry:0,0,0;pitch:1;roll:2;yaw:-33;vgx:0;vgy:0;vgz:0;"
      "templ:60;temph:63;tof:10;h:0;bat:71;baro:17.84;time:0;agx:10.00;agy:-98.00;"
      "agz:-988.00;\r\n");
  REQUIRE(wait_for([&] { return fleet.telemetry(1).has_state; }));
  const auto t2 = fleet.telemetry(1);
  CHECK(t2.battery == 71);
  CHECK(t2.yaw_deg == -33);
  CHECK(t2.roll_deg == 2);
  CHECK_FALSE(fleet.telemetry(0).has_state);

  // An action: request -> the drone gets "takeoff" -> its ok is matched to uav1 only.
  d1.send_state("tof:10;h:0;bat:90;");
  REQUIRE(wait_for([&] { return fleet.telemetry(0).has_state; }));
  REQUIRE(fleet.request(0, tello::Action::takeoff, 42));
  fleet.notify();
  REQUIRE(d1.expect("takeoff"));
  REQUIRE(wait_for([&] { return fleet.telemetry(0).flight == tello::FlightStatus::taking_off; }));
  d1.reply("ok");
  REQUIRE(wait_for([&] { return fleet.telemetry(0).action.result == tello::ActionResult::ok; }));
  CHECK(fleet.telemetry(0).action.seq == 42);
  CHECK(fleet.telemetry(0).flight == tello::FlightStatus::flying);
  CHECK(fleet.telemetry(1).action.result == tello::ActionResult::none);

  // A reply nobody waits for (uav2 has nothing outstanding) is stale; garbage is counted.
  d2.reply("ok");
  d2.reply(std::string(1, '\xCC'));
  REQUIRE(wait_for([&] {
    const auto c = fleet.counters();
    return c.stale_replies >= 1 && c.garbage >= 1;
  }));

  // A stranger at 127.0.0.79 is dropped and counted, on both sockets.
  {
    boost::asio::io_context io;
    udp::socket s(io);
    s.open(udp::v4());
    s.bind(udp::endpoint(boost::asio::ip::make_address_v4("127.0.0.79"), 0));
    const auto local = boost::asio::ip::make_address_v4("127.0.0.1");
    s.send_to(boost::asio::buffer(std::string("ok")), udp::endpoint(local, kCmdLocalPort));
    s.send_to(boost::asio::buffer(std::string("h:100;tof:100;")), udp::endpoint(local, kStatePort));
  }
  REQUIRE(wait_for([&] { return fleet.counters().dropped_unknown_source >= 2; }));
  CHECK(fleet.telemetry(1).h_cm == 0);  // nothing from the stranger reached a drone

  const auto c = fleet.counters();
  CHECK(c.tx >= 5);
  CHECK(c.rx >= 8);
  fleet.stop();
  fleet.stop();  // idempotent
}

TEST_CASE("fleet_io: bad input is refused with clear errors") {
  auto cfg = test_config();  // own ports (31901, 31891): may run beside the test above
  cfg.command_local_port = 31901;
  cfg.state_port = 31891;
  CHECK_THROWS_WITH((tello::FleetIo({{"uav1", "not-an-ip", ""}}, cfg)),
                    Catch::Contains("uav1") && Catch::Contains("not-an-ip"));
  CHECK_THROWS_WITH((tello::FleetIo({{"uav1", "127.0.0.71", ""}, {"uav2", "127.0.0.71", ""}}, cfg)),
                    Catch::Contains("uav2") && Catch::Contains("another drone"));
  auto bad_port = cfg;
  bad_port.state_port = 70000;
  CHECK_THROWS_WITH((tello::FleetIo(two_drones(), bad_port)), Catch::Contains("70000"));

  tello::FleetIo fleet(two_drones(), cfg);
  CHECK_FALSE(fleet.request(5, tello::Action::land, 1));  // no such drone
  CHECK_FALSE(fleet.request(0, tello::Action::none, 1));
  fleet.set_rc(9, tello::RcCommand{{1, 1, 1, 1}, true});  // ignored
  CHECK(fleet.telemetry(9).link == tello::LinkState::connecting);
  CHECK(fleet.telemetry(0).battery == -1);

  // A port already taken: start() names the address.
  boost::asio::io_context io;
  udp::socket squatter(io);
  squatter.open(udp::v4());
  squatter.bind(udp::endpoint(boost::asio::ip::make_address_v4("127.0.0.1"), 31891));
  CHECK_THROWS_WITH(fleet.start(), Catch::Contains("127.0.0.1:31891"));
}

// Issue #18: the datagrams one I/O event makes the Links send go out together (tello/send_batch):
// with eight drones streaming rc, the sendmmsg calls are a fraction of the datagrams. Sent one by
// one, the two counts would be equal. Own addresses: FleetIo on 127.0.45.1, drones .11-.18.
TEST_CASE("fleet_io: one wake-up sends every drone's rc in one sendmmsg") {
  constexpr int kDrones = 8;
  DroneSet set("127.0.45", kDrones);
  auto& drones = set.drones;
  tello::FleetIo fleet(set.addresses, test::fleet_test_config("127.0.45.1"));
  fleet.start();
  REQUIRE(set.handshake(fleet));
  const tello::Counters before = fleet.counters();
  for (int round = 1; round <= 20; ++round) {  // the loop's ticks: every mailbox, then one wake
    for (int i = 0; i < kDrones; ++i)
      fleet.set_rc(static_cast<std::size_t>(i), tello::RcCommand{{round, 0, 0, 0}, true});
    fleet.notify();
    for (auto& d : drones) REQUIRE(d->expect("rc " + std::to_string(round) + " 0 0 0"));
  }
  // Counters are published each ~20 ms timer tick: wait until they show this run's rc.
  REQUIRE(wait_for([&] { return fleet.counters().tx >= before.tx + 20 * kDrones; }));
  const tello::Counters after = fleet.counters();
  const std::uint64_t datagrams = after.tx - before.tx;
  const std::uint64_t calls = after.send_syscalls - before.send_syscalls;
  INFO("datagrams " << datagrams << ", sendmmsg calls " << calls);
  CHECK(calls >= 20);
  CHECK(calls * 4 <= datagrams);  // eight per wake-up; timer ticks send all eight together too
  CHECK(after.send_errors == before.send_errors);
  fleet.stop();
}

TEST_CASE("fleet_io: rc_ready sends the drones below it now and the rest at notify") {
  // Pipelining (issue #18): the loop hands each computed chunk over with rc_ready(upto); only
  // mailboxes below upto are read, and the tick is told sent (rc_sent_tick_ns, hook) only after
  // notify().
  constexpr int kDrones = 8;
  DroneSet set("127.0.47", kDrones);
  auto& drones = set.drones;
  tello::FleetIo fleet(set.addresses, test::fleet_test_config("127.0.47.1"));
  fleet.start();
  REQUIRE(set.handshake(fleet));
  struct Hook final : tello::RcSentHook {
    std::atomic<int> n{0};
    void rc_sent() noexcept override { n.fetch_add(1); }
  } hook;
  fleet.set_rc_sent_hook(&hook);
  for (int round = 1; round <= 3; ++round) {
    CAPTURE(round);
    const std::string want = "rc " + std::to_string(round) + " 0 0 0";
    const std::int64_t tick = 1000 * round;
    for (int i = 0; i < kDrones; ++i)  // every mailbox written, but only 3 handed over
      fleet.set_rc(static_cast<std::size_t>(i), tello::RcCommand{{round, 0, 0, 0}, true});
    fleet.rc_ready(3);
    for (int i = 0; i < 3; ++i) REQUIRE(drones[static_cast<std::size_t>(i)]->expect(want));
    // Two timer passes later the others still have not got this tick's rc, nor is it told sent.
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    for (int i = 3; i < kDrones; ++i) {
      char buf[256];
      udp::endpoint from;
      boost::system::error_code ec;
      for (;;) {
        const std::size_t n = drones[static_cast<std::size_t>(i)]->cmd.receive_from(
            boost::asio::buffer(buf), from, 0, ec);
        if (ec) break;
        CHECK(std::string(buf, n) != want);
      }
    }
    CHECK(fleet.rc_sent_tick_ns() != tick);
    CHECK(hook.n.load() == round - 1);
    fleet.notify(tick);
    for (int i = 3; i < kDrones; ++i) REQUIRE(drones[static_cast<std::size_t>(i)]->expect(want));
    REQUIRE(wait_for([&] { return fleet.rc_sent_tick_ns() == tick && hook.n.load() == round; }));
  }
  // An upto past the fleet is the whole fleet (clamped), not a crash.
  for (int i = 0; i < kDrones; ++i)
    fleet.set_rc(static_cast<std::size_t>(i), tello::RcCommand{{9, 0, 0, 0}, true});
  fleet.rc_ready(1000);
  for (auto& d : drones) REQUIRE(d->expect("rc 9 0 0 0"));
  fleet.set_rc_sent_hook(nullptr);
  fleet.stop();
}
