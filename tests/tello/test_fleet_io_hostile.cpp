// FleetIo under hostile datagrams: only a drone's configured address ip:drone_port changes that
// drone's state; everything else is dropped and counted by reason (fleet_io.hpp Counters).
// Addresses used only by this file: drones 127.0.9.1 and 127.0.9.2 on UDP 31889, the daemon
// side on 127.0.9.100 (31900 commands, 31890 state), a stranger at 127.0.9.200; the second case
// has its own (drone 127.0.9.11, daemon side 127.0.9.110); and impostors
// bound to a drone's IP on an ephemeral port. Waits are bounded polls (up to 5 s), never timing
// assertions.
#include <catch2/catch.hpp>

#include <boost/asio.hpp>
#include <chrono>
#include <functional>
#include <optional>
#include <string>
#include <thread>

#include "fleet_io_test.hpp"
#include "skein/tello/fleet_io.hpp"

using namespace skein;
using boost::asio::ip::udp;
using test::kCmdLocalPort;
using test::kDronePort;
using test::kStatePort;
using test::wait_for;

namespace {

const char* const kLocal = "127.0.9.100";
const std::string kGoodState =
    "mid:-1;x:0;y:0;z:0;mpry:0,0,0;pitch:0;roll:0;yaw:0;vgx:0;vgy:0;vgz:0;templ:60;temph:63;"
    "tof:10;h:0;bat:80;baro:17.84;time:0;agx:10.00;agy:-98.00;agz:-988.00;\r\n";

// The second test case's own addresses (ctest -j runs the two cases at the same time).
const char* const kLocal2 = "127.0.9.110";
const char* const kDrone2 = "127.0.9.11";

/// A UDP socket bound to ip:port (port 0: ephemeral) that sends to the daemon's sockets on
/// `daemon_ip`.
struct Sender {
  boost::asio::io_context io;
  udp::socket sock{io};
  udp::endpoint daemon;  // who sent the last command (drones only)
  std::string daemon_ip;

  explicit Sender(const std::string& ip, unsigned short port = 0, const std::string& to = kLocal)
      : daemon_ip(to) {
    sock.open(udp::v4());
    sock.bind(udp::endpoint(boost::asio::ip::make_address_v4(ip), port));
    sock.non_blocking(true);
  }
  udp::endpoint daemon_ep(unsigned short port) const {
    return udp::endpoint(boost::asio::ip::make_address_v4(daemon_ip), port);
  }
  void to_cmd(const std::string& d) {
    sock.send_to(boost::asio::buffer(d), daemon_ep(kCmdLocalPort));
  }
  void to_state(const std::string& d) {
    sock.send_to(boost::asio::buffer(d), daemon_ep(kStatePort));
  }
  /// Receives until `want` arrives; false after the bounded wait.
  bool expect(const std::string& want) {
    char buf[2048];
    bool got = false;
    wait_for([&] {
      boost::system::error_code ec;
      for (;;) {
        const std::size_t n = sock.receive_from(boost::asio::buffer(buf), daemon, 0, ec);
        if (ec) return false;
        if (std::string(buf, n) == want) return got = true;
      }
    });
    return got;
  }
};

tello::FleetOptions test_config() {
  return test::fleet_test_config(kLocal);
}

std::vector<tello::DroneAddress> two_drones() {
  return {{"uav1", "127.0.9.1", ""}, {"uav2", "127.0.9.2", ""}};
}

}  // namespace

TEST_CASE(
    "fleet_io hostile: replies count only from ip:drone_port, state by IP, strangers counted") {
  Sender d1("127.0.9.1", kDronePort), d2("127.0.9.2", kDronePort);
  tello::FleetIo fleet(two_drones(), test_config());
  fleet.start();
  REQUIRE(d1.expect("command"));
  REQUIRE(d2.expect("command"));

  // An impostor on uav1's IP but another port: its "ok" is dropped as wrong_port (replies come
  // from the drone's command socket only); no handshake completes from it.
  Sender imp1("127.0.9.1");
  imp1.to_cmd("ok");
  REQUIRE(wait_for([&] { return fleet.counters().wrong_port == 1; }));
  CHECK_FALSE(fleet.telemetry(0).sdk_mode);
  CHECK_FALSE(fleet.telemetry(0).has_state);

  // A stranger (no drone's IP) on both sockets: unknown source, no drone changed.
  Sender stranger("127.0.9.200", kDronePort);
  stranger.to_cmd("ok");
  stranger.to_state(kGoodState);
  REQUIRE(wait_for([&] { return fleet.counters().dropped_unknown_source == 2; }));
  CHECK_FALSE(fleet.telemetry(0).sdk_mode);
  CHECK_FALSE(fleet.telemetry(1).sdk_mode);
  CHECK_FALSE(fleet.telemetry(0).has_state);
  CHECK_FALSE(fleet.telemetry(1).has_state);

  // uav2's own address answers uav2's handshake: uav2 only.
  d2.to_cmd("ok");
  REQUIRE(wait_for([&] { return fleet.telemetry(1).sdk_mode; }));
  CHECK_FALSE(fleet.telemetry(0).sdk_mode);

  // uav2's state sent to the COMMAND socket is read as a reply (a value or stale), never as state.
  const auto rx0 = fleet.counters().rx;
  d2.to_cmd(kGoodState);
  REQUIRE(wait_for([&] { return fleet.counters().rx > rx0; }));
  CHECK_FALSE(fleet.telemetry(1).has_state);

  // uav2's real state reaches uav2 only.
  d2.to_state(kGoodState);
  REQUIRE(wait_for([&] { return fleet.telemetry(1).has_state; }));
  CHECK(fleet.telemetry(1).battery == 80);
  CHECK_FALSE(fleet.telemetry(0).has_state);

  // Finally uav1's own address completes uav1's handshake.
  d1.to_cmd("ok");
  REQUIRE(wait_for([&] { return fleet.telemetry(0).sdk_mode; }));
  const auto c = fleet.counters();
  CHECK(c.wrong_port == 1);
  CHECK(c.dropped_unknown_source == 2);
  CHECK(c.oversize == 0);
  CHECK(c.bad_state == 0);
  // State is told apart by source IP only (the firmware's state source port is undocumented):
  // uav1's IP from another port is uav1's state, and it is not counted as wrong_port.
  imp1.to_state(kGoodState);
  REQUIRE(wait_for([&] { return fleet.telemetry(0).has_state; }));
  CHECK(fleet.counters().wrong_port == 1);
  fleet.stop();
}

TEST_CASE(
    "fleet_io hostile: oversize, empty and junk datagrams from a drone are dropped by reason") {
  Sender d1(kDrone2, kDronePort, kLocal2);
  tello::FleetIo fleet({{"uav1", kDrone2, ""}}, test::fleet_test_config(kLocal2));
  fleet.start();
  REQUIRE(d1.expect("command"));

  // Longer than kMaxDatagram, even when it starts as a valid state: dropped unparsed.
  d1.to_state(kGoodState + std::string(65000 - kGoodState.size(), 'x'));
  d1.to_state(kGoodState + std::string(tello::kMaxDatagram + 1 - kGoodState.size(), 'x'));
  d1.to_cmd("ok" + std::string(tello::kMaxDatagram, ' '));
  REQUIRE(wait_for([&] { return fleet.counters().oversize == 3; }));
  CHECK_FALSE(fleet.telemetry(0).has_state);
  CHECK_FALSE(fleet.telemetry(0).sdk_mode);

  // Empty datagrams on both sockets.
  d1.to_state("");
  d1.to_cmd("");
  REQUIRE(wait_for([&] { return fleet.counters().empty == 2; }));

  // Binary junk: a state that does not parse, a reply that is no reply.
  d1.to_state(std::string("\xCC\x58\x00\x7C\x60\x01\x02", 7));
  d1.to_cmd(std::string("\xCC\x00\xFF", 3));
  REQUIRE(wait_for([&] {
    const auto c = fleet.counters();
    return c.bad_state == 1 && c.garbage_replies == 1;
  }));
  CHECK(fleet.counters().garbage == 2);
  CHECK_FALSE(fleet.telemetry(0).has_state);
  CHECK_FALSE(fleet.telemetry(0).sdk_mode);

  // Exactly kMaxDatagram bytes is still read (a valid state padded with spaces).
  d1.to_state(kGoodState + std::string(tello::kMaxDatagram - kGoodState.size(), ' '));
  REQUIRE(wait_for([&] { return fleet.telemetry(0).has_state; }));
  CHECK(fleet.counters().oversize == 3);
  fleet.stop();
}
