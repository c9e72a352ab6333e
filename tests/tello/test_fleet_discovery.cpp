// FleetIo's discovery over real loopback sockets: drones named by serial alone are found by the
// sweep of tello.discovery (127.0.0.80/29 here: only this test uses it), a serial at two
// addresses is a duplicate, a missing one unresolved, and a drone that reboots at a new address
// is found there. FleetIo on 127.0.0.1:31902 (commands) and :31892 (state). Waits are bounded
// polls, never timing assertions.
#include <poll.h>
#include <catch2/catch.hpp>

#include <atomic>
#include <boost/asio.hpp>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "fleet_io_test.hpp"
#include "skein/tello/cidr.hpp"
#include "skein/tello/fleet_io.hpp"

using namespace skein;
using boost::asio::ip::udp;
using test::kDronePort;
using test::wait_for;

namespace {

/// Tellos at 127.0.0.x:31889 answering command/sn?/battery?/sdk?/wifi? on one thread.
class Tellos {
 public:
  ~Tellos() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  void add(const std::string& ip, const std::string& serial) {
    std::lock_guard<std::mutex> lock(mu_);
    auto d = std::make_unique<Drone>();
    d->sock.open(udp::v4());
    d->sock.bind(udp::endpoint(boost::asio::ip::make_address_v4(ip), kDronePort));
    d->sock.non_blocking(true);
    d->serial = serial;
    drones_[ip] = std::move(d);
    if (!thread_.joinable()) thread_ = std::thread([this] { run(); });
  }
  void remove(const std::string& ip) {
    std::lock_guard<std::mutex> lock(mu_);
    drones_.erase(ip);
  }

 private:
  struct Drone {
    boost::asio::io_context io;
    udp::socket sock{io};
    std::string serial;
  };
  void run() {
    while (!stop_) {
      {
        std::lock_guard<std::mutex> lock(mu_);
        for (auto& [ip, d] : drones_) {
          char buf[256];
          udp::endpoint from;
          boost::system::error_code ec;
          const std::size_t n = d->sock.receive_from(boost::asio::buffer(buf), from, 0, ec);
          if (ec) continue;
          const std::string c(buf, n);
          const std::map<std::string, std::string> answers = {{"command", "ok"},
                                                              {"sn?", d->serial},
                                                              {"battery?", "80"},
                                                              {"sdk?", "30"},
                                                              {"wifi?", "90"}};
          const auto it = answers.find(c);
          if (it != answers.end()) d->sock.send_to(boost::asio::buffer(it->second), from, 0, ec);
        }
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
  std::mutex mu_;
  std::map<std::string, std::unique_ptr<Drone>> drones_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

tello::FleetOptions options() {
  tello::FleetOptions c = test::fleet_test_config("127.0.0.1");
  c.command_local_port = 31902;
  c.state_port = 31892;
  c.command_timeout_s = 0.2;
  c.link_timeout_s = 0.6;
  c.discovery = {"127.0.0.80/29"};
  c.discovery_interval_s = 1.0;
  return c;
}

}  // namespace

TEST_CASE("fleet discovery: found, duplicate, unresolved, a moved drone is found again") {
  Tellos tellos;
  tellos.add("127.0.0.81", "SERIALA");
  tellos.add("127.0.0.83", "SERIALB");
  tellos.add("127.0.0.84", "SERIALB");  // the same serial twice
  tellos.add("127.0.0.85", "SERIALD");  // uavD's configured address: never swept
  tello::FleetIo io({{"uavA", "", "SERIALA"},
                     {"uavB", "", "SERIALB"},
                     {"uavC", "", "SERIALC"},
                     {"uavD", "127.0.0.85", "SERIALX"}},
                    options());
  CHECK(io.telemetry(0).identity == tello::Identity::pending);
  io.start();
  REQUIRE(wait_for([&] { return io.telemetry(0).identity == tello::Identity::ok; }));
  CHECK(std::string(io.telemetry(0).address) == "127.0.0.81");
  CHECK(std::string(io.telemetry(0).serial) == "SERIALA");
  CHECK(wait_for([&] { return io.telemetry(0).sdk_version == 30; }));
  REQUIRE(wait_for([&] { return io.telemetry(1).identity == tello::Identity::duplicate; }));
  CHECK(std::string(io.telemetry(1).address).empty());
  CHECK(io.telemetry(2).identity == tello::Identity::unresolved);
  CHECK(tello::identity_problem(io.telemetry(2)) != nullptr);
  // uavD sits at its configured ip and reports another serial: a mismatch, from its own Link.
  REQUIRE(wait_for([&] { return io.telemetry(3).identity == tello::Identity::mismatch; }));
  CHECK(std::string(io.telemetry(3).serial) == "SERIALD");
  CHECK(io.counters().sweep_replies > 0);
  CHECK(io.counters().sweeps >= 1);

  // uavA reboots and DHCP gives it another address: the link is lost, the periodic sweep finds
  // its serial at 127.0.0.82 and its Link handshakes there.
  tellos.remove("127.0.0.81");
  tellos.add("127.0.0.82", "SERIALA");
  REQUIRE(wait_for([&] { return std::string(io.telemetry(0).address) == "127.0.0.82"; }));
  REQUIRE(wait_for([&] { return io.telemetry(0).identity == tello::Identity::ok; }));

  // lab scan through FleetIo: the sweep merged with the linked drones.
  std::string why;
  std::atomic<bool> done{false};
  std::vector<tello::SweptDrone> got;
  REQUIRE(io.scan(tello::subnet_hosts(*tello::parse_cidr("127.0.0.80/29", why)),
                  [&](std::vector<tello::SweptDrone> v) {
                    got = std::move(v);
                    done = true;
                  }));
  REQUIRE(wait_for([&] { return done.load(); }));
  REQUIRE(got.size() == 4);  // .82 (linked: its own data), .83, .84, .85 (linked)
  CHECK(tello::ipv4_text(got[0].address) == "127.0.0.82");
  CHECK(std::string(got[0].serial) == "SERIALA");
  CHECK(std::string(got[1].serial) == "SERIALB");
  CHECK(std::string(got[3].serial) == "SERIALD");
  io.stop();
}
