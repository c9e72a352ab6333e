// The control socket under hostile clients: every refused line or connection is counted by
// reason (ControlCounters), the counters ride in the status reply, and an idle-connection flood
// cannot lock an operator out. Sockets: Unix sockets in fresh /tmp/skein-hostile-* dirs. Reads
// are hang-guarded (5 s), never timing assertions.
#include <poll.h>
#include <stdlib.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "skein/daemon/control_socket.hpp"
#include "skein/daemon/status.hpp"
#include "socket_client.hpp"

namespace fs = std::filesystem;
using namespace skein::daemon;
using nlohmann::json;
using namespace std::chrono_literals;

namespace {

using skein::test::Client;
using TempDir = skein::test::TempDir;

struct Fixture {
  TempDir dir;
  std::string path = (dir.path / "skeind.sock").string();
  skein::rt::SpscRing<OpRequest> to_loop{8};
  skein::rt::SpscRing<OpReply> from_loop{8};
  ControlSocketOptions opts() const {
    ControlSocketOptions o;
    o.path = path;
    return o;
  }
  StatusProvider status = [] { return json{{"state", "idle"}, {"counters", {{"tello_rx", 7}}}}; };
};

}  // namespace

TEST_CASE("control socket hostile: junk lines are counted by reason and listed in status") {
  Fixture fx;
  auto o = fx.opts();
  o.max_line = 256;
  ControlSocket cs(o, fx.to_loop, fx.from_loop, fx.status, nullptr);
  cs.start();
  {
    Client c(fx.path);
    CHECK(c.ask("\x13\xff\xfe random \x01 bytes")["ok"] == false);
    CHECK(c.ask(R"({"cmd":"status")")["ok"] == false);  // cut off: malformed JSON too
    CHECK(c.ask(R"({"cmd":"fly"})")["ok"] == false);
    CHECK(c.ask(R"([1,2])")["ok"] == false);
    CHECK(c.ask(R"({"cmd":"land","drone":5})")["ok"] == false);
    CHECK(c.ask("   ")["ok"] == false);
    const ControlCounters k = cs.counters();
    CHECK(k[ControlCounter::malformed_json] == 2);
    CHECK(k[ControlCounter::unknown_cmd] == 1);
    CHECK(k[ControlCounter::bad_request] == 3);
    CHECK(k[ControlCounter::requests] == 6);
  }
  {
    Client c(fx.path);
    c.send_raw(std::string(1000, '{'));
    CHECK(json::parse(c.line())["error"] == "request line too long (max 256 bytes)");
  }
  Client c(fx.path);
  const json r = c.ask(R"({"cmd":"status"})");
  REQUIRE(r["ok"] == true);
  const json& k = r["status"]["counters"];
  CHECK(k["tello_rx"] == 7);  // the provider's counters are kept
  CHECK(k["control_malformed_json"] == 2);
  CHECK(k["control_unknown_cmd"] == 1);
  CHECK(k["control_bad_request"] == 3);
  CHECK(k["control_line_too_long"] == 1);
  CHECK(k["control_too_many_clients"] == 0);
  CHECK(cs.counters()[ControlCounter::requests] == 7);
  cs.stop();
}

TEST_CASE("control socket hostile: idle connections are evicted for a new client, busy ones not") {
  Fixture fx;
  auto o = fx.opts();
  o.max_clients = 4;
  o.reply_timeout = 10s;  // requests stay in flight for the whole test
  SECTION("nothing idle long enough: the newcomer is refused and counted") {
    o.evict_idle_after = 1h;
    ControlSocket cs(o, fx.to_loop, fx.from_loop, fx.status, nullptr);
    cs.start();
    std::vector<std::unique_ptr<Client>> flood;
    for (int i = 0; i < 4; ++i) flood.push_back(std::make_unique<Client>(fx.path));
    CHECK(flood[0]->ask(R"({"cmd":"status"})")["ok"] == true);  // all 4 are admitted
    Client extra(fx.path);
    CHECK(extra.line().find("too many clients (max 4)") != std::string::npos);
    CHECK(cs.counters()[ControlCounter::too_many_clients] == 1);
    CHECK(cs.counters()[ControlCounter::evicted_idle] == 0);
    cs.stop();
  }
  SECTION("idle connections make room, oldest first; one with a request in flight stays") {
    o.evict_idle_after = 0ms;
    ControlSocket cs(o, fx.to_loop, fx.from_loop, fx.status, nullptr);
    cs.start();
    Client waiting(fx.path);
    waiting.send_raw("{\"cmd\":\"hold\"}\n");  // nobody plays the loop: in flight for 10 s
    for (int k = 0; k < 5000 && fx.to_loop.size() < 1; ++k) std::this_thread::sleep_for(1ms);
    REQUIRE(fx.to_loop.size() == 1);
    std::vector<std::unique_ptr<Client>> flood;
    for (int i = 0; i < 3; ++i) flood.push_back(std::make_unique<Client>(fx.path));
    CHECK(flood[2]->ask(R"({"cmd":"status"})")["ok"] == true);  // 4 admitted
    // Each newcomer (kept open) evicts the longest-idle flood connection, never `waiting`.
    std::vector<std::unique_ptr<Client>> ops;
    for (int i = 0; i < 3; ++i) {
      ops.push_back(std::make_unique<Client>(fx.path));
      CHECK(ops.back()->ask(R"({"cmd":"status"})")["ok"] == true);
    }
    for (auto& f : flood) CHECK(f->line().empty());  // evicted: EOF
    CHECK(cs.counters()[ControlCounter::evicted_idle] == 3);
    CHECK(cs.counters()[ControlCounter::too_many_clients] == 0);
    // `waiting` is still connected: its request times out later with a reply, not an EOF.
    pollfd p{waiting.fd, POLLIN, 0};
    CHECK(::poll(&p, 1, 0) == 0);
    cs.stop();
  }
}

TEST_CASE("status table: the drops line lists the non-zero counters only, or none") {
  const json with = {
      {"counters",
       {{"tello_unknown_source", 12}, {"mocap_oversize", 0}, {"control_malformed_json", 3}}}};
  const std::string t = format_status_table(with);
  CHECK(t.find("drops: control_malformed_json=3 tello_unknown_source=12\n") != std::string::npos);
  CHECK(t.find("mocap_oversize") == std::string::npos);
  const json zero = {{"counters", {{"tello_unknown_source", 0}}}};
  CHECK(format_status_table(zero).find("drops: none\n") != std::string::npos);
}
