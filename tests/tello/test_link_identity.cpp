// Link's identity queries (sn?, sdk?, wifi? after each handshake) on the fake clock, and the
// identity verdict FleetIo publishes from them.
#include <catch2/catch.hpp>

#include <cstring>
#include <string>

#include "link_bench.hpp"
#include "skein/tello/fleet_io.hpp"

using namespace link_bench;

namespace {

LinkParams identifying() {
  LinkParams p = params();
  p.identify = true;
  return p;
}

/// Ticks until the link sends something new (or `limit` passes); returns it ("" none). With
/// `alive`, a ground state datagram every 100 ms keeps the link from being lost.
std::string next_sent(Bench& b, std::int64_t limit = 2 * kS, bool alive = false) {
  const std::size_t n = b.rec.sent.size();
  const std::int64_t end = b.now + limit;
  while (b.now < end && b.rec.sent.size() == n) {
    b.now += 10 * kMs;
    if (alive && b.now % (100 * kMs) == 0) b.link.on_state(state(0, 10), b.now);
    b.link.tick(b.now);
  }
  return b.rec.sent.size() > n ? b.rec.sent.back().text : std::string();
}

}  // namespace

TEST_CASE("link identity: sn?, sdk?, wifi? once after the handshake, each after the gap") {
  Bench b(identifying());
  b.connect();
  CHECK_FALSE(b.link.identity_done());
  CHECK(next_sent(b) == "sn?");
  const std::int64_t t_sn = b.rec.sent.back().t;
  CHECK(t_sn - b.rec.sent[b.rec.sent.size() - 2].t >= 120 * kMs);  // the command gap
  b.link.on_reply("0TQZH79ED00W3D\r\n", b.now);
  CHECK(std::string(b.link.serial()) == "0TQZH79ED00W3D");
  CHECK(next_sent(b) == "sdk?");
  CHECK(b.rec.sent.back().t - t_sn >= 120 * kMs);
  b.link.on_reply("30", b.now);
  CHECK(b.link.sdk_version() == 30);
  CHECK(next_sent(b) == "wifi?");
  b.link.on_reply("90", b.now);
  CHECK(b.link.wifi_snr() == 90);
  CHECK(b.link.identity_done());
  // Nothing more until the keepalive (battery?), which comes at its usual pace.
  CHECK(next_sent(b, 4 * kS, true) == "");
  CHECK(next_sent(b, 2 * kS, true) == "battery?");
  CHECK(b.rec.count("sn?") == 1);
}

TEST_CASE("link identity: a plain Tello (unknown command: sdk?) and an unanswered query") {
  Bench b(identifying());
  b.connect();
  REQUIRE(next_sent(b) == "sn?");
  b.link.on_reply("no-serial#", b.now);  // a value that is no serial: not taken
  CHECK(std::string(b.link.serial()).empty());
  REQUIRE(next_sent(b) == "sdk?");
  b.link.on_reply("unknown command: sdk?", b.now);
  CHECK(b.link.sdk_version() == 13);
  REQUIRE(next_sent(b) == "wifi?");
  // wifi? never answered: retried `retries` (3) times after its timeout and guard, then given up.
  for (int i = 0; i < 3; ++i) REQUIRE(next_sent(b, 3 * kS, true) == "wifi?");
  CHECK_FALSE(b.link.identity_done());
  next_sent(b, 1500 * kMs, true);
  CHECK(b.link.identity_done());
  CHECK(b.link.wifi_snr() == -1);
  CHECK(b.rec.count("wifi?") == 4);
}

TEST_CASE("link identity: an action request wins over a pending query") {
  Bench b(identifying());
  b.connect();
  b.feed_state(0, 10, 2);  // on the ground; a tick after the command gap sent sn?
  REQUIRE(b.rec.last() == "sn?");
  REQUIRE(b.link.request(Action::takeoff, 1, b.now));
  b.link.on_reply("0TQZSERIAL01", b.now);  // the query's answer frees the link
  CHECK(next_sent(b) == "takeoff");        // before sdk?: the action goes first
  CHECK(b.link.flight() == FlightStatus::taking_off);
  // During the takeoff no query goes out (the firmware is busy for seconds).
  b.feed_state(80, 90, 30);  // 3 s of climbing telemetry
  CHECK(b.rec.count("sdk?") == 0);
  b.link.on_reply("ok", b.now);
  b.feed_state(80, 90, 1);
  CHECK(b.link.flight() == FlightStatus::flying);
  CHECK(next_sent(b) == "sdk?");  // resumed once it flies
  // A land preempts an outstanding query at once.
  REQUIRE(b.link.request(Action::land, 2, b.now + 200 * kMs));
  CHECK(b.rec.last() == "land");
}

TEST_CASE("link identity: a new handshake (link lost, drone rebooted) asks again") {
  Bench b(identifying());
  b.connect();
  REQUIRE(next_sent(b) == "sn?");
  b.link.on_reply("SERIALA", b.now);
  REQUIRE(next_sent(b) == "sdk?");
  b.link.on_reply("20", b.now);
  REQUIRE(next_sent(b) == "wifi?");
  b.link.on_reply("70", b.now);
  REQUIRE(b.link.identity_done());
  b.tick_until(b.now + 3500 * kMs);  // silence: link lost, handshake again
  CHECK(b.link.link_state() == LinkState::lost);
  CHECK(b.rec.last() == "command");
  b.link.on_reply("ok", b.now);
  CHECK(std::string(b.link.serial()).empty());
  CHECK(next_sent(b) == "sn?");
  b.link.on_reply("SERIALB", b.now);
  CHECK(std::string(b.link.serial()) == "SERIALB");
}

TEST_CASE("link identity: without LinkParams::identify nothing is asked") {
  Bench b;  // identify off (the default)
  b.connect();
  CHECK(next_sent(b, 4 * kS, true) == "");
  CHECK_FALSE(b.link.identity_done());
}

TEST_CASE("identity verdict and its problem text") {
  CHECK(identity_verdict("", "ANY", true) == Identity::unchecked);
  CHECK(identity_verdict("SN1", "", false) == Identity::pending);
  CHECK(identity_verdict("SN1", "SN1", true) == Identity::ok);
  CHECK(identity_verdict("SN1", "SN2", false) == Identity::mismatch);
  CHECK(identity_verdict("SN1", "", true) == Identity::mismatch);  // answered nothing usable
  Telemetry t;
  CHECK(identity_problem(t) == nullptr);
  t.identity = Identity::ok;
  CHECK(identity_problem(t) == nullptr);
  for (Identity i :
       {Identity::pending, Identity::mismatch, Identity::unresolved, Identity::duplicate}) {
    t.identity = i;
    REQUIRE(identity_problem(t) != nullptr);
    CHECK(std::strlen(identity_problem(t)) > 20);
  }
  t.identity = Identity::mismatch;
  const std::string no_serial = identity_problem(t);
  std::strcpy(t.serial, "OTHER");
  CHECK(std::string(identity_problem(t)) != no_serial);
  CHECK(identity_name(Identity::duplicate) == "duplicate");
}
