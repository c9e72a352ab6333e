// daemon::FlightStack: the parts skeind and skein-bench fly with, built once. Real sockets on
// loopback on ports of its own (311xx; no server answers: every link stays connecting, no mocap
// frame arrives), so this never meets the integration tests' or the bench's fixed ports.
#include <catch2/catch.hpp>

#include <chrono>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <thread>

#include "fake_lab.hpp"
#include "skein/daemon/flight_stack.hpp"

using namespace skein;

namespace {

config::Config loopback_config(int n) {
  config::Config c = *test::make_config(n);
  c.mocap.server_ip = "127.0.0.1";
  c.mocap.local_ip = "127.0.0.1";
  c.mocap.command_port = 31101;  // nobody listens: requests go unanswered
  c.mocap.data_port = 31105;
  c.tello.local_ip = "127.0.0.1";
  c.tello.command_local_port = 31103;
  c.tello.state_port = 31104;
  c.tello.drone_port = 31102;
  c.loop.rate_hz = 200;
  c.flight_log.enabled = false;
  c.flight_log.directory =
      (std::filesystem::temp_directory_path() / "skein-test-flight-stack").string();
  return c;
}

template <typename Pred>
bool wait_for(Pred pred) {  // pred may consume (a pop): called until true, once
  for (int k = 0; k < 1000; ++k) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

}  // namespace

TEST_CASE("flight stack: builds from a config, ticks, answers, serves status, stops cleanly") {
  daemon::FlightStackOptions o;
  o.planner = daemon::PlannerKind::inline_;
  daemon::FlightStack stack(loopback_config(3), o);
  CHECK(stack.size() == 3);
  CHECK(stack.names() == std::vector<std::string>{"uav1", "uav2", "uav3"});
  CHECK(stack.loop().heartbeat() == 0);  // built, not started
  stack.start();
  REQUIRE(wait_for([&] { return stack.loop().heartbeat() > 5; }));

  daemon::OpRequest r;
  r.id = 9;
  r.kind = daemon::OpKind::start;
  REQUIRE(stack.requests().push(r));
  daemon::OpReply rep;
  REQUIRE(wait_for([&] { return stack.replies().pop(rep); }));
  CHECK(rep.id == 9);
  CHECK_FALSE(rep.accepted);  // no drone answers: every link is still connecting
  CHECK(std::string(rep.reason).find("link is connecting") != std::string::npos);

  const nlohmann::json j = stack.status_json();
  INFO(j.dump());
  REQUIRE(j["drones"].is_array());
  REQUIRE(j["drones"].size() == 3);
  CHECK(j["drones"][0].contains("mocap_body"));
  CHECK(j["mocap"]["protocol"] == "natnet");
  CHECK(j["mocap"]["frames"] == 0);
  CHECK(j["loop"].contains("aligned_ticks"));
  CHECK(stack.status().fleet().tick > 5);

  stack.stop();
  const auto beat = stack.loop().heartbeat();
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  CHECK(stack.loop().heartbeat() == beat);  // stopped means stopped
  stack.stop();                             // idempotent; the destructor stops again
}

TEST_CASE("flight stack: refuses a config with no mocap backend, with a clear error") {
  config::Config c = loopback_config(2);
  c.mocap.protocol = static_cast<config::MocapProtocol>(99);  // no backend in this build
  CHECK_THROWS_WITH(daemon::FlightStack(c),
                    Catch::Contains("no mocap backend for the configured protocol"));
}

TEST_CASE("flight stack: a loop config the loop refuses throws, and what was built goes cleanly") {
  config::Config c = loopback_config(2);
  c.loop.align_to_mocap = true;
  c.mocap.rate_hz = 10;  // below the loop's rate: alignment cannot hold
  c.loop.rate_hz = 50;
  CHECK_THROWS_AS(daemon::FlightStack(c), std::invalid_argument);
}
