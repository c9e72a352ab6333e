// tello::Link on a fake clock with an in-memory transport (no sockets, no sleeping).
#include <catch2/catch.hpp>

#include <algorithm>
#include <string>
#include <vector>

#include "link_bench.hpp"
#include "skein/tello/link.hpp"

using namespace link_bench;

TEST_CASE("link: handshake retries fast, then at the slow pace, until ok") {
  Bench b;
  CHECK(b.link.link_state() == LinkState::connecting);
  b.link.tick(0);
  CHECK(b.rec.count("command") == 1);
  b.tick_until(900 * kMs);
  CHECK(b.rec.count("command") == 1);  // nothing before the timeout
  b.tick_until(3 * kS + 500 * kMs);    // timeouts at 1, 2, 3 s: three fast retries
  CHECK(b.rec.count("command") == 4);
  b.tick_until(8 * kS + 900 * kMs);  // 4th failure at 4 s: next try only at 9 s
  CHECK(b.rec.count("command") == 4);
  CHECK(b.link.link_state() == LinkState::connecting);
  CHECK_FALSE(b.link.sdk_mode());
  b.tick_until(9 * kS + 100 * kMs);
  CHECK(b.rec.count("command") == 5);
  CHECK(b.link.counters().timeouts == 4);
  b.link.on_reply("ok", b.now);
  CHECK(b.link.sdk_mode());
  CHECK(b.link.link_state() == LinkState::ok);
  CHECK_FALSE(b.link.busy());
}

TEST_CASE("link: a command times out, its late reply is stale, the retry gets the answer") {
  Bench b;
  b.connect();
  b.feed_state(50, 60, 3);  // flying
  REQUIRE(b.link.flight() == FlightStatus::flying);
  REQUIRE(b.link.request(Action::stop, 7, b.now));
  b.link.tick(b.now);
  CHECK(b.rec.count("stop") == 1);
  CHECK(b.link.action_status().result == ActionResult::pending);
  const std::int64_t sent = b.now;
  b.tick_until(sent + 1 * kS);  // timeout
  CHECK(b.link.counters().timeouts == 1);
  CHECK(b.rec.count("stop") == 1);  // guard: no retry while a late reply may come
  b.now += 300 * kMs;
  b.link.on_reply("ok", b.now);  // the late reply to the first "stop"
  CHECK(b.link.counters().stale_replies == 1);
  CHECK(b.link.action_status().result == ActionResult::pending);
  b.tick_until(sent + 2 * kS + 100 * kMs);
  CHECK(b.rec.count("stop") == 2);  // retried (harmless)
  b.link.on_reply("ok", b.now);
  CHECK(b.link.action_status().seq == 7);
  CHECK(b.link.action_status().result == ActionResult::ok);
}

TEST_CASE("link: a stale reply is never taken for the next command") {
  Bench b;
  b.connect();
  // Keepalive probe outstanding ("battery?"): a stray "ok" does not fit a query and is stale.
  b.feed_state(0, 10, 51);  // state flows (else the link is lost), no datagram sent for 5 s
  REQUIRE(b.rec.last() == "battery?");
  b.link.on_reply("ok", b.now);
  CHECK(b.link.counters().stale_replies == 1);
  CHECK(b.link.busy());
  b.link.on_reply("55\r\n", b.now);
  CHECK(b.link.battery() == 55);
  CHECK_FALSE(b.link.busy());

  // A reply with nothing outstanding is stale.
  b.link.on_reply("ok", b.now);
  CHECK(b.link.counters().stale_replies == 2);

  // Takeoff outstanding, land waits for it: the takeoff's "ok" must not complete the land.
  b.feed_state(0, 10, 2);
  REQUIRE(b.link.request(Action::takeoff, 1, b.now));
  b.link.tick(b.now);
  REQUIRE(b.rec.last() == "takeoff");
  CHECK(b.link.flight() == FlightStatus::taking_off);
  b.now += 500 * kMs;
  REQUIRE(b.link.request(Action::land, 2, b.now));
  CHECK(b.rec.count("land") == 0);  // held: the busy firmware would refuse it
  b.feed_state(40, 50, 1);          // it is in the air now
  b.link.on_reply("ok", b.now);     // the takeoff's ok
  CHECK(b.link.counters().stale_replies == 2);
  CHECK(b.link.action_status().seq == 2);
  CHECK(b.link.action_status().result == ActionResult::pending);
  b.link.tick(b.now);
  REQUIRE(b.rec.last() == "land");
  CHECK(b.link.action_status().result == ActionResult::pending);
  b.link.on_reply("ok", b.now);  // the land's ok, drone still descending: wait for the ground
  CHECK(b.link.action_status().result == ActionResult::ok);
  CHECK(b.link.flight() == FlightStatus::landing);
  b.feed_state(0, 10, 2);
  CHECK(b.link.flight() == FlightStatus::landed);
}

TEST_CASE("link: garbage replies are counted and ignored") {
  Bench b;
  b.connect();
  REQUIRE(b.link.request(Action::stop, 3, b.now));
  b.link.tick(b.now + 200 * kMs);
  b.link.on_reply(std::string(1, '\xCC'), b.now + 250 * kMs);
  b.link.on_reply(std::string(1, '\xFF'), b.now + 260 * kMs);
  CHECK(b.link.counters().garbage == 2);
  CHECK(b.link.busy());
  b.link.on_reply("error Not joystick\r\n", b.now + 300 * kMs);
  CHECK(b.link.action_status().result == ActionResult::error);
  CHECK(std::string(b.link.action_status().error) == "error Not joystick");
}

TEST_CASE("link: keepalive keeps traffic inside the 15 s auto-land window") {
  Bench b;
  b.connect();
  b.rec.sent.clear();
  // 60 s, state every 100 ms, each probe answered: no gap between datagrams exceeds keepalive.
  const std::int64_t end = b.now + 60 * kS;
  while (b.now < end) {
    b.now += 100 * kMs;
    b.link.on_state("h:0;tof:10;", b.now);  // no bat: the battery comes from the probe
    b.link.tick(b.now);
    if (b.link.busy()) b.link.on_reply("64", b.now);
  }
  REQUIRE(b.rec.sent.size() >= 10);
  std::int64_t prev = b.rec.sent.front().t, max_gap = 0;
  for (const auto& s : b.rec.sent) {
    max_gap = std::max(max_gap, s.t - prev);
    prev = s.t;
    CHECK(s.text == "battery?");
  }
  CHECK(max_gap <= 5 * kS + 100 * kMs);
  CHECK(max_gap < 15 * kS);
  CHECK(b.link.battery() == 64);
  CHECK(b.link.link_state() == LinkState::ok);

  // rc streaming is traffic: no probe while rc flows.
  b.rec.sent.clear();
  for (int i = 0; i < 500; ++i) {  // 10 s at 50 Hz
    b.now += 20 * kMs;
    b.link.set_rc({0, 0, 0, 0});
    b.link.tick(b.now);
    if (i % 5 == 0) b.link.on_state("h:0;tof:10;", b.now);
  }
  CHECK(b.rec.count("rc 0 0 0 0") == 500);
  CHECK(b.rec.count("battery?") == 0);
}

TEST_CASE("link: rc expects no reply and only the latest value goes out") {
  Bench b;
  b.link.set_rc({10, 10, 10, 10});
  b.link.tick(0);
  CHECK(b.rec.count("rc 10 10 10 10") == 0);  // not before SDK mode
  b.connect();
  b.link.set_rc({1, 2, 3, 4});
  b.link.set_rc({5, -6, 7, -8});
  b.link.tick(b.now);
  CHECK(b.rec.last() == "rc 5 -6 7 -8");
  CHECK(b.rec.count("rc 1 2 3 4") == 0);
  CHECK_FALSE(b.link.busy());  // nothing awaits a reply
  const std::size_t n = b.rec.sent.size();
  b.link.tick(b.now + 20 * kMs);  // no new value: nothing sent
  CHECK(b.rec.sent.size() == n);
  b.link.set_rc({300, -300, 0, 0});
  b.link.tick(b.now + 40 * kMs);
  CHECK(b.rec.last() == "rc 100 -100 0 0");
  // A command still goes out while rc streams, and the rc stream does not wait for its reply.
  REQUIRE(b.link.request(Action::stop, 1, b.now + 50 * kMs));
  b.link.set_rc({1, 1, 1, 1});
  b.link.tick(b.now + 200 * kMs);
  CHECK(b.rec.count("stop") == 1);
  CHECK(b.rec.last() == "rc 1 1 1 1");
  b.link.clear_rc();
  b.link.tick(b.now + 220 * kMs);
  CHECK(b.rec.last() == "rc 1 1 1 1");
}

TEST_CASE("link: emergency and land preempt an outstanding command after the command gap") {
  Bench b;
  b.connect();
  b.feed_state(60, 70, 3);
  REQUIRE(b.link.flight() == FlightStatus::flying);
  REQUIRE(b.link.request(Action::stop, 1, b.now));
  b.link.tick(b.now);
  REQUIRE(b.link.busy());
  REQUIRE(b.rec.last() == "stop");
  const std::int64_t stop_at = b.now;
  REQUIRE(b.link.request(Action::emergency, 2, b.now + kMs));
  CHECK(b.rec.count("emergency") == 0);  // 1 ms after `stop`: the firmware would drop it
  CHECK(b.link.action_status().action == Action::emergency);
  // rc is suppressed while the emergency waits for the gap.
  b.link.set_rc({0, 50, 0, 0});
  b.link.tick(b.now + 20 * kMs);
  CHECK(b.rec.count("rc 0 50 0 0") == 0);
  b.now = stop_at + 119 * kMs;
  b.link.tick(b.now);
  CHECK(b.rec.count("emergency") == 0);  // the default gap has 20 ms margin over ~0.1 s
  b.now = stop_at + 120 * kMs;
  b.link.tick(b.now);
  REQUIRE(b.rec.last() == "emergency");  // at the first tick after the gap
  CHECK(b.rec.sent.back().t - stop_at == 120 * kMs);
  CHECK_FALSE(b.link.busy());  // nothing waits on it
  CHECK(b.link.action_status().result == ActionResult::ok);

  // land preempts the handshake of a lost link: sent whatever the link state, after the gap.
  Bench c;
  c.link.tick(0);
  REQUIRE(c.rec.last() == "command");
  REQUIRE(c.link.request(Action::land, 9, 10 * kMs));
  CHECK(c.rec.last() == "command");
  c.now = 120 * kMs;
  c.link.tick(c.now);
  CHECK(c.rec.last() == "land");
  CHECK(c.link.flight() == FlightStatus::landing);
  // takeoff without SDK mode is refused with a reason.
  REQUIRE(c.link.request(Action::takeoff, 10, 140 * kMs));
  CHECK(c.link.action_status().result == ActionResult::error);
  CHECK(std::string(c.link.action_status().error) == "landing in progress");
}

TEST_CASE("link: emergency without a reply is done when sent and the drone counts as fallen") {
  Bench b;
  b.connect();
  b.feed_state(80, 90, 3);
  REQUIRE(b.link.flight() == FlightStatus::flying);
  b.now += 200 * kMs;
  REQUIRE(b.link.request(Action::emergency, 4, b.now));
  REQUIRE(b.rec.last() == "emergency");
  CHECK(b.link.action_status().result == ActionResult::ok);
  CHECK(b.link.action_status().attempts == 1);
  CHECK_FALSE(b.link.busy());
  CHECK(b.link.flight() == FlightStatus::landing);  // falling
  // No reply ever comes: nothing times out, nothing is retried while it falls.
  b.feed_state(40, 50, 2);
  b.feed_state(0, 10, 1);
  CHECK(b.link.flight() == FlightStatus::landing);
  b.feed_state(0, 10, 1);
  CHECK(b.link.flight() == FlightStatus::landed);
  CHECK(b.link.counters().timeouts == 0);
  CHECK(b.link.quality(b.now).lost == 0);  // not counted as a lost reply
  b.tick_until(b.now + 30 * kS, 100 * kMs);
  CHECK(b.rec.count("emergency") == 1);

  // Firmware that does answer: its late "ok" is stale, never the next command's reply.
  Bench c;
  c.connect();
  c.feed_state(80, 90, 3);
  c.now += 200 * kMs;
  REQUIRE(c.link.request(Action::emergency, 5, c.now));
  c.now += 150 * kMs;
  c.link.tick(c.now);
  c.link.on_reply("ok", c.now);  // 150 ms later: the emergency's own reply
  CHECK(c.link.counters().stale_replies == 1);
  c.feed_state(0, 10, 3);
  REQUIRE(c.link.flight() == FlightStatus::landed);
  c.now += 2 * kS;
  REQUIRE(c.link.request(Action::takeoff, 6, c.now));
  c.link.tick(c.now);
  REQUIRE(c.rec.last() == "takeoff");
  c.link.on_reply("error Motor stop", c.now + 50 * kMs);
  CHECK(c.link.action_status().result == ActionResult::error);

  // Dropped by the firmware (fresh telemetry still airborne 2 s later): sent again, never waited.
  Bench e;
  e.connect();
  e.feed_state(80, 90, 3);
  REQUIRE(e.link.request(Action::emergency, 8, e.now));
  const std::int64_t t0 = e.now;
  while (e.now < t0 + 2500 * kMs) e.feed_state(80, 90);
  CHECK(e.rec.count("emergency") == 2);
  e.feed_state(0, 10, 2);
  CHECK(e.link.flight() == FlightStatus::landed);
  e.tick_until(e.now + 10 * kS, 100 * kMs);
  CHECK(e.rec.count("emergency") == 2);
}

TEST_CASE("link: a refused land is retried after the command gap within the budget") {
  Bench b;
  b.connect();
  b.feed_state(80, 90, 3);
  b.now += 200 * kMs;
  REQUIRE(b.link.request(Action::land, 3, b.now));
  REQUIRE(b.rec.last() == "land");
  b.now += 45 * kMs;
  b.link.on_reply("error Not joystick", b.now);
  CHECK(b.link.flight() == FlightStatus::landing);
  CHECK(b.link.action_status().result == ActionResult::pending);
  CHECK(b.link.action_status().error_kind == ErrorKind::not_joystick);
  b.tick_until(b.now + 70 * kMs, 10 * kMs);
  CHECK(b.rec.count("land") == 1);  // 115 ms after the first land: inside the gap
  b.tick_until(b.now + 10 * kMs, 10 * kMs);
  CHECK(b.rec.count("land") == 2);
  // Refused every time: the budget (1 + retries) ends it with the drone's error.
  for (int i = 0; i < 3; ++i) {
    b.now += 45 * kMs;
    b.link.on_reply("error", b.now);
    b.tick_until(b.now + 100 * kMs, 10 * kMs);
  }
  CHECK(b.rec.count("land") == 4);
  CHECK(b.link.counters().stale_replies == 0);  // every refusal was the land's own
  CHECK(b.link.action_status().result == ActionResult::error);
  CHECK(b.link.action_status().error_kind == ErrorKind::bare);
  CHECK(b.link.action_status().attempts == 4);
  CHECK(b.link.flight() == FlightStatus::flying);  // still up: the supervisor decides
  std::int64_t prev = -kS;
  for (const auto& s : b.rec.sent)
    if (s.text == "land") {
      CHECK(s.t - prev >= 120 * kMs);
      prev = s.t;
    }

  // A land whose reply is lost without telemetry is retried after its timeout and the guard.
  Bench c;
  c.connect();
  REQUIRE(c.link.request(Action::land, 4, c.now + 200 * kMs));
  c.now += 200 * kMs;
  c.link.tick(c.now);
  REQUIRE(c.rec.count("land") == 1);
  const std::int64_t t0 = c.now;
  while (c.now < t0 + 20 * kS + 500 * kMs) {
    c.now += 100 * kMs;
    c.link.on_reply("55", c.now);  // a stray value keeps the link up; never fits the land
    c.link.tick(c.now);
  }
  CHECK(c.rec.count("land") == 1);
  c.tick_until(t0 + 21 * kS + 100 * kMs);
  CHECK(c.rec.count("land") == 2);
  CHECK(c.link.action_status().result == ActionResult::pending);
  c.feed_state(0, 10, 2);
  CHECK(c.link.flight() == FlightStatus::landed);
  CHECK(c.link.action_status().result == ActionResult::ok);
}

TEST_CASE("link: every non-rc command keeps the command gap") {
  // Handshake retries, keepalive probes, queued actions, retries and preempting land/emergency,
  // driven by requests and replies at awkward moments: no two non-rc datagrams closer than the
  // gap (0.1 s the firmware needs, plus margin).
  Bench b;
  std::uint32_t seq = 0;
  std::uint64_t x = 12345;  // a fixed LCG: the same sequence every run
  auto rnd = [&](int n) {
    x = x * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<int>((x >> 33) % static_cast<std::uint64_t>(n));
  };
  const char* replies[] = {"ok", "error", "error Not joystick", "55", "\xCC", "error Auto land"};
  const Action actions[] = {Action::takeoff, Action::land, Action::emergency, Action::stop};
  for (int step = 0; step < 6000; ++step) {  // 2 min at 20 ms
    b.now += 20 * kMs;
    if (step % 5 == 0) b.link.on_state(state(rnd(2) ? 80 : 0, rnd(2) ? 90 : 10), b.now);
    if (rnd(40) == 0) b.link.request(actions[rnd(4)], ++seq, b.now);
    if (rnd(8) == 0) b.link.on_reply(replies[rnd(6)], b.now);
    b.link.set_rc({1, 2, 3, 4});
    b.link.tick(b.now);
  }
  std::int64_t prev = -kS;
  std::size_t non_rc = 0, land = 0, emergency = 0, command = 0;
  for (const auto& s : b.rec.sent) {
    if (s.text.rfind("rc ", 0) == 0) continue;
    ++non_rc;
    land += s.text == "land";
    emergency += s.text == "emergency";
    command += s.text == "command";
    CHECK(s.t - prev >= 120 * kMs);
    prev = s.t;
  }
  CHECK(non_rc > 100);
  CHECK(land > 5);
  CHECK(emergency > 5);
  CHECK(command > 0);
}

TEST_CASE("link: state_since_ns marks where the current state stream began") {
  Bench b;
  CHECK(b.link.state_since_ns() == 0);
  b.connect();
  const std::int64_t first = b.now + 100 * kMs;
  for (int i = 0; i < 10; ++i) {
    b.now += 100 * kMs;
    b.link.on_state(state(0, 10), b.now);
  }
  CHECK(b.link.state_since_ns() == first);  // 1 s of stream: state_hz reads 5 over its 2 s window
  CHECK(b.link.quality(b.now).state_hz == Approx(5.0));
  // A gap shorter than the rate window is part of the same stream ...
  b.now += 1500 * kMs;
  b.link.on_state(state(0, 10), b.now);
  CHECK(b.link.state_since_ns() == first);
  // ... one as long as the window starts a new one.
  b.now += LinkQuality::kStateWindowNs;
  b.link.on_state(state(0, 10), b.now);
  CHECK(b.link.state_since_ns() == b.now);
}

TEST_CASE("link: quality shows state rate, lost replies and the round trip") {
  Bench b;
  LinkQuality q = b.link.quality(0);
  CHECK(q.state_hz == 0);
  CHECK(q.rtt_samples == 0);
  CHECK(q.rtt_p50_ms < 0);
  b.connect();  // `command` answered after 10 ms
  q = b.link.quality(b.now);
  CHECK(q.answered == 1);
  CHECK(q.rtt_p50_ms == Approx(10.0));
  // 10 Hz state for 3 s: 10/s over the 2 s window.
  for (int i = 0; i < 30; ++i) {
    b.now += 100 * kMs;
    b.link.on_state(state(0, 10), b.now);
    b.link.tick(b.now);
  }
  CHECK(b.link.quality(b.now).state_hz == Approx(10.0));
  CHECK(b.link.quality(b.now + 1 * kS).state_hz == Approx(5.0));  // silent for 1 s
  CHECK(b.link.quality(b.now + 3 * kS).state_hz == 0);
  // 99 answered `stop`s at 40..89 ms and one at 500 ms, then 4 lost (timed out).
  Bench c;
  c.connect();
  for (int i = 0; i < 100; ++i) {
    c.now += 200 * kMs;
    c.link.on_state(state(0, 10), c.now);
    REQUIRE(c.link.request(Action::stop, static_cast<std::uint32_t>(i + 1), c.now));
    c.link.tick(c.now);
    REQUIRE(c.link.busy());
    const std::int64_t rtt = i == 50 ? 500 * kMs : (40 + i % 50) * kMs;
    c.now += rtt;
    c.link.on_reply("ok", c.now);
    REQUIRE_FALSE(c.link.busy());
  }
  q = c.link.quality(c.now);
  CHECK(q.rtt_samples == LinkQuality::kRttSamples);  // the last 64 replies
  CHECK(q.lost == 0);
  CHECK(q.lost_pct == 0);
  // The last 64: i = 36..99: 41..89 ms once, 76..89 ms twice, one 500 ms; rank 32 is 72 ms.
  CHECK(q.rtt_p50_ms == Approx(72.0));
  CHECK(q.rtt_p99_ms == Approx(500.0));  // nearest rank 64 of 64
  for (int i = 0; i < 4; ++i) {
    c.now += 200 * kMs;
    c.link.on_state(state(0, 10), c.now);
    REQUIRE(c.link.request(Action::stop, static_cast<std::uint32_t>(200 + i), c.now));
    c.tick_until(c.now + 2100 * kMs);
    c.link.on_state(state(0, 10), c.now);
  }
  q = c.link.quality(c.now);
  CHECK(q.lost >= 4);
  CHECK(q.window == LinkQuality::kLossWindow);
  CHECK(q.lost_pct == Approx(100.0 * static_cast<double>(q.lost) / LinkQuality::kLossWindow));
  c.link.on_reply("\xFF", c.now);
  CHECK(c.link.quality(c.now).garbage == 1);
}

TEST_CASE("link: error replies are classified into the action status") {
  struct Case {
    const char* reply;
    ErrorKind kind;
  };
  const Case cases[] = {{"error Motor stop", ErrorKind::motor_stop},
                        {"error Not joystick", ErrorKind::not_joystick},
                        {"error No valid imu", ErrorKind::no_valid_imu},
                        {"error Auto land", ErrorKind::auto_land},
                        {"error", ErrorKind::bare},
                        {"unknown command: takeoff", ErrorKind::unknown_command}};
  for (const Case& k : cases) {
    Bench b;
    b.connect();
    b.feed_state(0, 10, 2);
    REQUIRE(b.link.request(Action::takeoff, 1, b.now));
    b.link.tick(b.now);
    b.link.on_reply(std::string(1, '\xCC'), b.now + 20 * kMs);  // garbage first: ignored
    CHECK(b.link.busy());
    b.link.on_reply(k.reply, b.now + 45 * kMs);
    INFO(k.reply);
    CHECK(b.link.action_status().result == ActionResult::error);
    CHECK(b.link.action_status().error_kind == k.kind);
    CHECK(b.link.flight() == FlightStatus::landed);
    CHECK(b.link.counters().garbage == 1);
  }
}

TEST_CASE("link: takeoff ok/error/timeout and the flight status") {
  Bench b;
  b.connect();
  b.feed_state(0, 10, 2);
  REQUIRE(b.link.request(Action::takeoff, 1, b.now));
  b.link.tick(b.now);
  CHECK(b.link.flight() == FlightStatus::taking_off);
  b.link.on_reply("error Motor stop", b.now + 100 * kMs);
  CHECK(b.link.flight() == FlightStatus::landed);
  CHECK(b.link.action_status().result == ActionResult::error);
  CHECK(std::string(b.link.action_status().error) == "error Motor stop");

  REQUIRE(b.link.request(Action::takeoff, 2, b.now + 200 * kMs));
  b.tick_until(b.now + 400 * kMs);
  REQUIRE(b.rec.count("takeoff") == 2);
  b.link.on_reply("ok", b.now);
  CHECK(b.link.flight() == FlightStatus::flying);
  CHECK(b.link.action_status().result == ActionResult::ok);
  REQUIRE(b.link.request(Action::takeoff, 3, b.now));
  CHECK(std::string(b.link.action_status().error) == "already flying");

  // Lost "ok": the timeout finds the drone airborne in telemetry and takes the takeoff as done.
  Bench c;
  c.connect();
  c.feed_state(0, 10, 2);
  REQUIRE(c.link.request(Action::takeoff, 5, c.now));
  c.link.tick(c.now);
  const std::int64_t t0 = c.now;
  while (c.now < t0 + 21 * kS) c.feed_state(80, 90);
  CHECK(c.rec.count("takeoff") == 1);  // never retried while airborne
  CHECK(c.link.action_status().result == ActionResult::ok);
  CHECK(c.link.flight() == FlightStatus::flying);
  CHECK_FALSE(c.link.found_flying());     // we flew it
  CHECK(c.rec.count("rc 0 0 0 0") >= 3);  // keepalive during the long wait, no second command

  // No "ok" and still on the ground with its motors running (it got the takeoff, so no early
  // resend: that is the dropped-takeoff test's case): takeoff is retried after the timeout and
  // the guard, being harmless there.
  Bench d;
  d.connect();
  d.feed_state(0, 10, 2);
  REQUIRE(d.link.request(Action::takeoff, 6, d.now));
  d.link.tick(d.now);
  const std::int64_t t1 = d.now;
  int k = 0;
  while (d.now < t1 + 20 * kS + 500 * kMs) d.feed_state(0, 10, 1, ++k / 10);
  CHECK(d.rec.count("takeoff") == 1);  // guard after the timeout
  while (d.now < t1 + 22 * kS) d.feed_state(0, 10, 1, ++k / 10);
  CHECK(d.rec.count("takeoff") == 2);
  CHECK(d.link.action_status().result == ActionResult::pending);
  CHECK(d.link.flight() == FlightStatus::taking_off);
}

TEST_CASE("link: a drone found flying is reported flying, then landed by land") {
  Bench b;
  b.connect();
  b.feed_state(90, 100, 2);
  CHECK(b.link.flight() == FlightStatus::flying);
  CHECK(b.link.found_flying());
  REQUIRE(b.link.request(Action::land, 4, b.now));
  CHECK(b.rec.last() == "land");
  b.link.set_rc({0, 0, 0, 0});
  b.link.tick(b.now);
  CHECK(b.rec.count("rc 0 0 0 0") == 0);  // no rc while landing
  b.feed_state(30, 40, 3);                // descending, no reply yet
  CHECK(b.link.flight() == FlightStatus::landing);
  b.feed_state(0, 10, 2);  // on the ground: done even without the "ok"
  CHECK(b.link.flight() == FlightStatus::landed);
  CHECK_FALSE(b.link.found_flying());
  CHECK(b.link.action_status().result == ActionResult::ok);
  b.link.on_reply("ok", b.now + 10 * kMs);  // its late ok is stale now
  CHECK(b.link.counters().stale_replies == 1);
}

TEST_CASE("link: a drone that lands by itself is seen landed") {
  Bench b;
  b.connect();
  b.feed_state(80, 90, 3);
  REQUIRE(b.link.flight() == FlightStatus::flying);
  b.feed_state(0, 10, 4);
  CHECK(b.link.flight() == FlightStatus::flying);  // a few samples are not enough
  b.feed_state(0, 10, 1);
  CHECK(b.link.flight() == FlightStatus::landed);
}

TEST_CASE("link: silence means lost, a rebooted drone is re-handshaken") {
  Bench b;
  b.connect();
  b.feed_state(80, 90, 3);
  const std::size_t handshakes = b.link.counters().handshakes;
  b.tick_until(b.now + 2900 * kMs);
  CHECK(b.link.link_state() == LinkState::ok);
  b.tick_until(b.now + 200 * kMs);
  CHECK(b.link.link_state() == LinkState::lost);
  CHECK_FALSE(b.link.sdk_mode());
  CHECK(b.link.counters().handshakes == handshakes + 1);  // `command` again, at once
  CHECK(b.rec.last() == "command");
  b.tick_until(b.now + 6 * kS);  // rebooting: retries keep coming
  CHECK(b.link.counters().handshakes >= handshakes + 4);
  CHECK(b.link.link_state() == LinkState::lost);
  // Back up, out of SDK mode, landed: it answers the next `command`.
  b.tick_until(b.now + 5 * kS);
  REQUIRE(b.rec.last() == "command");
  b.link.on_reply("ok", b.now + 5 * kMs);
  CHECK(b.link.sdk_mode());
  CHECK(b.link.link_state() == LinkState::ok);
  b.feed_state(0, 10, 6);
  CHECK(b.link.flight() == FlightStatus::landed);
}

TEST_CASE("link: state alone keeps the link alive but SDK mode needs the handshake") {
  Bench b;
  b.link.tick(0);
  b.link.on_state(state(0, 10), 100 * kMs);
  CHECK(b.link.link_state() == LinkState::connecting);
  CHECK(b.link.has_state());
  CHECK(b.link.battery() == 80);
  b.link.on_state("\xCC", 200 * kMs);
  CHECK(b.link.counters().bad_state == 1);
  b.link.on_reply("ok", 300 * kMs);
  CHECK(b.link.link_state() == LinkState::ok);
}

TEST_CASE(
    "link: a land outstanding when a rebooting drone goes silent does not starve the handshake") {
  // Seen in flight (tests/integration/test_faults.cpp): a follower rebooted mid-flight, the daemon
  // asked it to land, the land waited 20 s for an "ok" a drone out of SDK mode never sends, and
  // retried, so the drone stayed "lost" long after it was back.
  Bench b;
  b.connect();
  b.feed_state(80, 90, 3);
  REQUIRE(b.link.request(Action::land, 7, b.now));
  REQUIRE(b.rec.last() == "land");
  const std::size_t handshakes = b.link.counters().handshakes;
  b.tick_until(b.now + 3100 * kMs);  // silent: lost
  REQUIRE(b.link.link_state() == LinkState::lost);
  // The land is still wanted, but `command` probes go out between its retries.
  b.tick_until(b.now + 3 * kS);
  CHECK(b.link.counters().handshakes > handshakes);
  CHECK(b.rec.count("land") >= 2);
  // Back, out of SDK mode, on the ground: it answers the next `command`.
  for (int i = 0; i < 500 && b.rec.last() != "command"; ++i) b.tick_until(b.now + 20 * kMs);
  REQUIRE(b.rec.last() == "command");
  b.link.on_reply("ok", b.now + 5 * kMs);
  CHECK(b.link.sdk_mode());
  CHECK(b.link.link_state() == LinkState::ok);
  b.feed_state(0, 10, 6);
  CHECK(b.link.flight() == FlightStatus::landed);
}

TEST_CASE("link: a land during the takeoff waits for the takeoff reply and keeps its budget") {
  // Review S1: the busy firmware refuses a land during the 5-7 s takeoff. Sent at once, the
  // land's `error` was discarded as the takeoff's late reply and the takeoff's `ok` then taken
  // for the land's: land reported ok while the drone hovered.
  Bench b;
  b.connect();
  b.feed_state(0, 10, 2);
  REQUIRE(b.link.request(Action::takeoff, 1, b.now));
  b.link.tick(b.now);
  REQUIRE(b.rec.last() == "takeoff");
  const std::int64_t t0 = b.now;
  b.now += 500 * kMs;
  REQUIRE(b.link.request(Action::land, 2, b.now));
  b.link.set_rc({0, 30, 0, 0});
  while (b.now < t0 + 6 * kS) b.feed_state(80, 90);  // climbing, then hovering
  CHECK(b.rec.count("land") == 0);
  CHECK(b.rec.count("rc 0 30 0 0") == 0);  // no rc while a land waits
  b.link.on_reply("ok", b.now);            // the takeoff's ok
  CHECK(b.link.action_status().result == ActionResult::pending);
  b.link.tick(b.now);
  REQUIRE(b.rec.last() == "land");  // as soon as the takeoff answered
  CHECK(b.link.flight() == FlightStatus::landing);
  b.now += 45 * kMs;
  b.link.on_reply("error Not joystick", b.now);  // refused: the land's own, first retry
  b.tick_until(b.now + 200 * kMs);
  CHECK(b.rec.count("land") == 2);
  CHECK(b.link.action_status().attempts == 2);
  CHECK(b.link.action_status().result == ActionResult::pending);
  b.feed_state(40, 50, 2);
  b.link.on_reply("ok", b.now);
  b.feed_state(0, 10, 2);
  CHECK(b.link.flight() == FlightStatus::landed);
  CHECK(b.link.action_status().seq == 2);
  CHECK(b.link.action_status().result == ActionResult::ok);

  // The takeoff refused or timed out: the held land goes then, no takeoff retry.
  for (const bool refused : {true, false}) {
    Bench c;
    c.connect();
    c.feed_state(0, 10, 2);
    REQUIRE(c.link.request(Action::takeoff, 1, c.now));
    c.link.tick(c.now);
    const std::int64_t t1 = c.now;
    REQUIRE(c.link.request(Action::land, 2, c.now + 300 * kMs));
    if (refused) {
      c.feed_state(0, 10, 5);
      c.link.on_reply("error Motor stop", c.now);
      c.link.tick(c.now);
    } else {
      while (c.now < t1 + 20 * kS + 100 * kMs) c.feed_state(0, 10);
    }
    INFO(refused);
    CHECK(c.rec.count("land") == 1);
    CHECK(c.rec.count("takeoff") == 1);
  }

  // An emergency during the takeoff never waits.
  Bench e;
  e.connect();
  e.feed_state(0, 10, 2);
  REQUIRE(e.link.request(Action::takeoff, 1, e.now));
  e.link.tick(e.now);
  e.feed_state(60, 70, 2);
  REQUIRE(e.link.request(Action::emergency, 2, e.now));
  CHECK(e.rec.last() == "emergency");
}

TEST_CASE("link: a displaced takeoff is remembered for its own timeout") {
  // Its late ok (5-7 s after it was sent) must not answer a later takeoff.
  Bench b;
  b.connect();
  b.feed_state(0, 10, 2);
  REQUIRE(b.link.request(Action::takeoff, 1, b.now));
  b.link.tick(b.now);
  const std::int64_t t0 = b.now;
  b.feed_state(30, 40, 5);
  REQUIRE(b.link.request(Action::emergency, 2, b.now));  // displaces the takeoff
  REQUIRE(b.rec.last() == "emergency");
  b.feed_state(0, 10, 3);
  REQUIRE(b.link.flight() == FlightStatus::landed);
  b.now = t0 + 3 * kS;
  REQUIRE(b.link.request(Action::takeoff, 3, b.now));
  b.link.tick(b.now);
  REQUIRE(b.rec.count("takeoff") == 2);
  b.now = t0 + 5500 * kMs;
  b.link.on_reply("ok", b.now);  // the first takeoff's late ok
  CHECK(b.link.counters().stale_replies == 1);
  CHECK(b.link.action_status().result == ActionResult::pending);
  CHECK(b.link.busy());
  b.link.on_reply("ok", b.now + 3 * kS);  // its own
  CHECK(b.link.action_status().result == ActionResult::ok);
}

TEST_CASE("link: a land the firmware dropped is resent when telemetry shows no descent") {
  // Review S2: no reply and still hovering 1.5 s after the land: sent again, within retries.
  Bench b;
  b.connect();
  b.feed_state(80, 90, 3);
  REQUIRE(b.link.request(Action::land, 5, b.now));
  REQUIRE(b.rec.last() == "land");
  const std::int64_t t0 = b.now;
  while (b.now < t0 + 1400 * kMs) b.feed_state(80, 90);
  CHECK(b.rec.count("land") == 1);
  while (b.now < t0 + 1700 * kMs) b.feed_state(80, 90);
  CHECK(b.rec.count("land") == 2);
  CHECK(b.link.action_status().attempts == 2);
  while (b.now < t0 + 10 * kS) b.feed_state(80, 90);
  CHECK(b.rec.count("land") == 4);  // 1 + retries, then it waits for the long timeout
  CHECK(b.link.action_status().result == ActionResult::pending);
  CHECK(b.link.counters().timeouts == 0);

  // Descending (no reply yet): not resent.
  Bench c;
  c.connect();
  c.feed_state(80, 90, 3);
  REQUIRE(c.link.request(Action::land, 6, c.now));
  for (int h = 78; h > 20; h -= 3) c.feed_state(h, h + 10);
  CHECK(c.rec.count("land") == 1);
  c.feed_state(0, 10, 2);
  CHECK(c.link.flight() == FlightStatus::landed);
  CHECK(c.link.action_status().result == ActionResult::ok);

  // No fresh telemetry after the land: nothing to judge by, no resend before the timeout.
  Bench d;
  d.connect();
  d.feed_state(80, 90, 3);
  REQUIRE(d.link.request(Action::land, 7, d.now));
  const std::int64_t t1 = d.now;
  while (d.now < t1 + 2500 * kMs) {
    d.now += 100 * kMs;
    d.link.on_reply("55", d.now);  // keeps the link up, never fits the land
    d.link.tick(d.now);
  }
  CHECK(d.rec.count("land") == 1);
}

TEST_CASE("link: a land goes out after neutral sticks, so a lost land leaves the drone hovering") {
  // Found by the 20 % loss flight: the firmware flies the last rc until another comes, and no rc
  // follows a land. A lost land then left a follower on its last stick (down) until it sat on
  // the floor with its motors on, which telemetry read as landed.
  Bench b;
  b.connect();
  b.feed_state(80, 90, 3);
  b.link.set_rc({5, 0, -40, 0});
  b.link.tick(b.now);
  REQUIRE(b.rec.last() == "rc 5 0 -40 0");
  b.now += 200 * kMs;
  REQUIRE(b.link.request(Action::land, 5, b.now));
  REQUIRE(b.rec.sent.size() >= 2);
  CHECK(b.rec.sent[b.rec.sent.size() - 2].text == "rc 0 0 0 0");
  CHECK(b.rec.last() == "land");
  // Hovering on neutral sticks, no reply: the land is resent (check_land), the rc is not.
  const std::int64_t t0 = b.now;
  while (b.now < t0 + 1700 * kMs) b.feed_state(80, 90);
  CHECK(b.rec.count("land") == 2);
  CHECK(b.rec.count("rc 0 0 0 0") == 1);

  // Sticks already neutral: the land goes alone.
  Bench c;
  c.connect();
  c.feed_state(80, 90, 3);
  c.link.set_rc({0, 0, 0, 0});
  c.link.tick(c.now);
  c.now += 200 * kMs;
  REQUIRE(c.link.request(Action::land, 6, c.now));
  CHECK(c.rec.last() == "land");
  CHECK(c.rec.count("rc 0 0 0 0") == 1);
}

TEST_CASE("link: a takeoff the firmware dropped is resent when the motors never started") {
  // Found by the 20 % loss flight on the realistic firmware: a lost takeoff waited the 20 s
  // takeoff timeout, then took 5-7 s, past the supervisor's 25 s takeoff deadline.
  Bench b;
  b.connect();
  b.feed_state(0, 10, 3);
  REQUIRE(b.link.request(Action::takeoff, 5, b.now));
  b.tick_until(b.now + 200 * kMs, 20 * kMs);
  REQUIRE(b.rec.count("takeoff") == 1);
  std::int64_t t0 = 0;
  for (const auto& sent : b.rec.sent)
    if (sent.text == "takeoff") t0 = sent.t;
  while (b.now < t0 + 2900 * kMs) b.feed_state(0, 10);  // on the ground, motor time 0
  CHECK(b.rec.count("takeoff") == 1);
  while (b.now < t0 + 3200 * kMs) b.feed_state(0, 10);
  CHECK(b.rec.count("takeoff") == 2);
  CHECK(b.link.action_status().attempts == 2);
  CHECK(b.link.flight() == FlightStatus::taking_off);
  while (b.now < t0 + 15 * kS) b.feed_state(0, 10);
  CHECK(b.rec.count("takeoff") == 4);  // 1 + retries, then the long timeout decides
  b.link.on_reply("ok", b.now);        // the last one arrived after all
  CHECK(b.link.action_status().result == ActionResult::ok);

  // The motors run (the drone got it, climbing slowly or still spooling up): never resent.
  Bench c;
  c.connect();
  c.feed_state(0, 10, 3);
  REQUIRE(c.link.request(Action::takeoff, 6, c.now));
  c.tick_until(c.now + 200 * kMs, 20 * kMs);
  const std::int64_t t1 = c.now;
  for (int k = 0; c.now < t1 + 6 * kS; ++k) c.feed_state(0, 10, 1, k / 10);
  CHECK(c.rec.count("takeoff") == 1);

  // A land held behind a takeoff that never arrived goes instead of a second takeoff.
  Bench d;
  d.connect();
  d.feed_state(0, 10, 3);
  REQUIRE(d.link.request(Action::takeoff, 7, d.now));
  d.tick_until(d.now + 200 * kMs, 20 * kMs);
  const std::int64_t t2 = d.now;
  REQUIRE(d.link.request(Action::land, 8, d.now));
  while (d.now < t2 + 3500 * kMs) d.feed_state(0, 10);
  CHECK(d.rec.count("takeoff") == 1);
  CHECK(d.rec.last() == "land");
}

TEST_CASE("link: an emergency under stale telemetry is resent and never taken as landed") {
  // Review S3: an outage says nothing about the drone; keep falling and resending, within
  // retries, spaced by emergency_check_ns; only fresh telemetry shows the ground.
  Bench b;
  b.connect();
  b.feed_state(80, 90, 3);
  b.tick_until(b.now + 3500 * kMs, 20 * kMs);  // telemetry stale (and link lost)
  REQUIRE(b.rec.count("emergency") == 0);
  REQUIRE(b.link.request(Action::emergency, 7, b.now));
  b.tick_until(b.now + 200 * kMs, 20 * kMs);  // after the gap to a `command` probe
  REQUIRE(b.rec.count("emergency") == 1);
  std::int64_t t0 = 0;
  for (const auto& s : b.rec.sent)
    if (s.text == "emergency") t0 = s.t;
  b.tick_until(t0 + 1900 * kMs, 20 * kMs);
  CHECK(b.rec.count("emergency") == 1);
  CHECK(b.link.flight() == FlightStatus::landing);
  b.tick_until(t0 + 2100 * kMs, 20 * kMs);
  CHECK(b.rec.count("emergency") == 2);
  b.tick_until(t0 + 30 * kS, 20 * kMs);
  CHECK(b.rec.count("emergency") == 4);             // 1 + retries
  CHECK(b.link.flight() == FlightStatus::landing);  // the supervisor decides
  std::int64_t prev = -100 * kS;
  for (const auto& s : b.rec.sent)
    if (s.text == "emergency") {
      CHECK(s.t - prev >= 2 * kS);
      prev = s.t;
    }
  CHECK(b.link.action_status().result == ActionResult::ok);
  REQUIRE(b.link.request(Action::land, 8, b.now));
  CHECK(std::string(b.link.action_status().error) == "emergency in progress");
  b.feed_state(0, 10, 2);  // back: on the ground
  CHECK(b.link.flight() == FlightStatus::landed);
  b.tick_until(b.now + 5 * kS, 20 * kMs);
  CHECK(b.rec.count("emergency") == 4);

  // Telemetry back after the budget showing it still up: flying, the supervisor decides.
  Bench c;
  c.connect();
  REQUIRE(c.link.request(Action::emergency, 9, c.now + 200 * kMs));
  c.tick_until(c.now + 10 * kS, 20 * kMs);
  CHECK(c.rec.count("emergency") == 4);
  CHECK(c.link.flight() == FlightStatus::landing);
  c.feed_state(80, 90, 3);
  CHECK(c.link.flight() == FlightStatus::flying);
}

TEST_CASE("link: takeoff and land completions are not round-trip samples") {
  // Review R4: their replies come when the manoeuvre ends, seconds later.
  Bench b;
  b.connect();  // one 10 ms sample
  b.feed_state(0, 10, 2);
  REQUIRE(b.link.request(Action::takeoff, 1, b.now));
  b.link.tick(b.now);
  const std::int64_t t0 = b.now;
  while (b.now < t0 + 6 * kS) b.feed_state(80, 90);
  b.link.on_reply("ok", b.now);  // 6 s after the takeoff
  REQUIRE(b.link.flight() == FlightStatus::flying);
  b.now += 200 * kMs;
  REQUIRE(b.link.request(Action::stop, 2, b.now));
  b.link.tick(b.now);
  REQUIRE(b.rec.last() == "stop");
  b.now += 40 * kMs;
  b.link.on_reply("ok", b.now);
  b.now += 200 * kMs;
  REQUIRE(b.link.request(Action::land, 3, b.now));
  REQUIRE(b.rec.last() == "land");
  for (int h = 78; h > 0; h -= 8) b.feed_state(h, h + 10);
  b.link.on_reply("ok", b.now);
  const LinkQuality q = b.link.quality(b.now);
  CHECK(q.answered == 4);  // command, takeoff, stop, land
  CHECK(q.rtt_samples == 2);
  CHECK(q.rtt_p99_ms == Approx(40.0));
  CHECK(q.rtt_p50_ms == Approx(10.0));
}
