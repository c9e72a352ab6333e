// Shared by the Link tests: a fake clock, an in-memory transport recording every datagram, a
// state-string maker and a Bench that drives one Link (no sockets, no sleeping).
#pragma once

#include <catch2/catch.hpp>

#include <algorithm>
#include <string>
#include <vector>

#include "skein/tello/link.hpp"

namespace link_bench {
using namespace skein::tello;

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kS = 1'000'000'000;

struct Recorder final : Transport {
  struct Sent {
    std::string text;
    std::int64_t t;
  };
  const std::int64_t* clock = nullptr;
  std::vector<Sent> sent;
  void send(std::string_view d) override { sent.push_back({std::string(d), clock ? *clock : 0}); }
  std::size_t count(std::string_view s) const {
    return static_cast<std::size_t>(
        std::count_if(sent.begin(), sent.end(), [&](const Sent& x) { return x.text == s; }));
  }
  std::string last() const { return sent.empty() ? std::string() : sent.back().text; }
};

inline std::string state(int h, int tof, int bat = 80, int motor_s = 0) {
  return "pitch:0;roll:0;yaw:10;vgx:0;vgy:0;vgz:0;templ:50;temph:52;tof:" + std::to_string(tof) +
         ";h:" + std::to_string(h) + ";bat:" + std::to_string(bat) +
         ";baro:1.00;time:" + std::to_string(motor_s) + ";agx:0.00;agy:0.00;agz:-1000.00;\r\n";
}

inline LinkParams params() {
  LinkParams p;  // 1 s command timeout, 20 s takeoff, 3 retries, 5 s keepalive, 3 s link timeout
  return p;
}

/// A fake drone world: a clock, the link, the recorder.
struct Bench {
  std::int64_t now = 0;
  Recorder rec;
  Link link;
  explicit Bench(const LinkParams& p = params()) : link(rec, p) { rec.clock = &now; }
  void tick_until(std::int64_t t, std::int64_t step = 20 * kMs) {
    while (now < t) {
      now = std::min(now + step, t);
      link.tick(now);
    }
  }
  /// Handshake with an immediate "ok".
  void connect() {
    link.tick(now);
    REQUIRE(rec.last() == "command");
    now += 10 * kMs;
    link.on_reply("ok\r\n", now);
    REQUIRE(link.sdk_mode());
    REQUIRE(link.link_state() == LinkState::ok);
  }
  void feed_state(int h, int tof, int n = 1, int motor_s = 0) {
    for (int i = 0; i < n; ++i) {
      now += 100 * kMs;
      link.on_state(state(h, tof, 80, motor_s), now);
      link.tick(now);
    }
  }
};

}  // namespace link_bench
