// The discovery sweep on a fake clock with a recording transport: rate limits, the per-address
// gap, replies matched by source, and every way an address can (not) answer.
#include <catch2/catch.hpp>

#include <algorithm>
#include <map>
#include <string>
#include <vector>

#include "skein/tello/cidr.hpp"
#include "skein/tello/sweep.hpp"

using namespace skein::tello;

namespace {

constexpr std::int64_t kMs = 1'000'000;

struct Sent {
  std::uint32_t to;
  std::string text;
  std::int64_t t;
};

struct Recorder final : SweepTransport {
  const std::int64_t* clock = nullptr;
  std::vector<Sent> sent;
  void send_to(std::uint32_t a, std::string_view d) override {
    sent.push_back({a, std::string(d), *clock});
  }
  std::vector<Sent> to(std::uint32_t a) const {
    std::vector<Sent> out;
    for (const auto& s : sent)
      if (s.to == a) out.push_back(s);
    return out;
  }
};

std::uint32_t ip(const char* text) {
  return *parse_ipv4(text);
}

/// A sweep and a set of fake drones that answer each datagram 5 ms later from a script
/// (command -> reply text; a missing entry: silence).
struct Bench {
  std::int64_t now = 0;
  Recorder rec;
  Sweep sweep;
  std::map<std::uint32_t, std::map<std::string, std::string>> drones;
  std::size_t answered = 0;
  Bench(const std::vector<std::uint32_t>& hosts, const SweepParams& p) : sweep(hosts, p) {
    rec.clock = &now;
  }
  void run(std::int64_t until, std::int64_t step = 5 * kMs) {
    while (now < until && !sweep.done()) {
      sweep.tick(now, rec);
      now += step;
      for (; answered < rec.sent.size(); ++answered) {
        const Sent& s = rec.sent[answered];
        const auto d = drones.find(s.to);
        if (d == drones.end()) continue;
        const auto r = d->second.find(s.text);
        if (r != d->second.end()) sweep.on_reply(s.to, r->second, now);
      }
    }
  }
};

std::map<std::string, std::string> tello(const std::string& serial) {
  return {{"command", "ok"}, {"sn?", serial}, {"battery?", "87"}, {"sdk?", "30"}, {"wifi?", "90"}};
}

}  // namespace

TEST_CASE("sweep: finds the drones of a /29 with serial, battery, sdk, snr, reply time") {
  std::string err;
  const auto hosts = subnet_hosts(*parse_cidr("127.0.0.0/29", err));
  REQUIRE(hosts.size() == 6);
  Bench b(hosts, SweepParams{});
  b.drones[ip("127.0.0.3")] = tello("0TQZSIM000003");
  b.drones[ip("127.0.0.1")] = tello("0TQZSIM000001");
  b.drones[ip("127.0.0.5")] = {{"command", "ok"},
                               {"sn?", "PLAIN1"},
                               {"battery?", "40"},
                               {"sdk?", "unknown command: sdk?"},
                               {"wifi?", "55"}};
  b.run(10'000 * kMs);
  REQUIRE(b.sweep.done());
  const auto found = b.sweep.found();
  REQUIRE(found.size() == 3);
  CHECK(ipv4_text(found[0].address) == "127.0.0.1");  // address order
  CHECK(std::string(found[0].serial) == "0TQZSIM000001");
  CHECK(found[0].battery == 87);
  CHECK(found[0].sdk == 30);
  CHECK(found[0].snr == 90);
  CHECK(found[0].reply_ms == Approx(5.0));
  CHECK(std::string(found[1].serial) == "0TQZSIM000003");
  CHECK(found[2].sdk == 13);  // a plain Tello
  CHECK(found[2].battery == 40);
  // Done after the last reply, well before the silent addresses' timeouts would add up.
  CHECK(b.now < 2000 * kMs);
  CHECK(b.sweep.counters().timeouts == 3);  // 127.0.0.2, .4, .6 never answered `command`
}

TEST_CASE("sweep: rate limit over all addresses, and the gap between datagrams to one address") {
  std::string err;
  const auto hosts = subnet_hosts(*parse_cidr("127.0.0.0/24", err));
  SweepParams p;
  p.rate_hz = 100;
  Bench b(hosts, p);
  b.drones[ip("127.0.0.7")] = tello("A1");
  b.run(20'000 * kMs, 20 * kMs);
  REQUIRE(b.sweep.done());
  // 254 commands + 4 queries at 100/s: never more than rate * window + the 25 ms catch-up.
  const auto& s = b.rec.sent;
  REQUIRE(s.size() == 258);
  for (std::size_t i = 0; i < s.size(); ++i) {
    std::size_t in_second = 0;
    for (std::size_t j = i; j < s.size() && s[j].t < s[i].t + 1000 * kMs; ++j) ++in_second;
    REQUIRE(in_second <= 103);
  }
  CHECK(s.back().t >= 2400 * kMs);  // 258 datagrams at 100/s take ~2.6 s
  const auto to7 = b.rec.to(ip("127.0.0.7"));
  REQUIRE(to7.size() == 5);
  CHECK(to7[0].text == "command");
  CHECK(to7[1].text == "sn?");
  CHECK(to7[4].text == "wifi?");
  for (std::size_t i = 1; i < to7.size(); ++i) CHECK(to7[i].t - to7[i - 1].t >= 120 * kMs);
}

TEST_CASE("sweep: garbage, error replies, a second answer, a drone silent to sn?") {
  std::vector<std::uint32_t> hosts = {ip("127.0.0.1"), ip("127.0.0.2"), ip("127.0.0.3"),
                                      ip("127.0.0.4")};
  hosts.push_back(ip("127.0.0.1"));  // listed twice: swept once
  Bench b(hosts, SweepParams{});
  b.drones[ip("127.0.0.1")] = {{"command", "\xcc"}};   // garbage only: no drone
  b.drones[ip("127.0.0.2")] = {{"command", "error"}};  // refuses SDK mode: no drone
  b.drones[ip("127.0.0.3")] = {{"command", "ok"}, {"battery?", "20"}};  // silent to sn?
  b.drones[ip("127.0.0.4")] = tello("TWICE");
  b.sweep.tick(0, b.rec);
  CHECK(b.rec.sent.size() == 1);  // the first tick: one datagram (the rate limit)
  b.run(5000 * kMs);
  REQUIRE(b.sweep.done());
  // An unexpected second `ok` from 127.0.0.4 and one from an address outside the sweep.
  b.sweep.on_reply(ip("127.0.0.4"), "ok", b.now);
  CHECK_FALSE(b.sweep.on_reply(ip("127.0.0.9"), "ok", b.now));
  CHECK_FALSE(b.sweep.covers(ip("127.0.0.9")));
  CHECK(b.sweep.covers(ip("127.0.0.1")));
  const auto found = b.sweep.found();
  REQUIRE(found.size() == 2);
  CHECK(ipv4_text(found[0].address) == "127.0.0.3");
  CHECK(std::string(found[0].serial).empty());  // it never answered sn?
  CHECK(found[0].battery == 20);
  CHECK(found[0].sdk == -1);
  CHECK(std::string(found[1].serial) == "TWICE");
  CHECK(b.sweep.counters().garbage == 1);
  CHECK(b.sweep.counters().unexpected == 1);
  CHECK(b.rec.to(ip("127.0.0.1")).size() == 1);
  CHECK(b.rec.to(ip("127.0.0.2")).size() == 1);
}

TEST_CASE("sweep: a value where ok was expected and ok where a value was expected are ignored") {
  Bench b({ip("127.0.0.1")}, SweepParams{});
  b.sweep.tick(0, b.rec);
  CHECK(b.sweep.on_reply(ip("127.0.0.1"), "87", 1 * kMs));  // no reply to `command`
  b.sweep.on_reply(ip("127.0.0.1"), "ok", 2 * kMs);
  b.sweep.tick(130 * kMs, b.rec);
  REQUIRE(b.rec.sent.back().text == "sn?");
  b.sweep.on_reply(ip("127.0.0.1"), "ok", 131 * kMs);  // a late duplicate ok: no serial
  b.sweep.on_reply(ip("127.0.0.1"), "SN42", 132 * kMs);
  CHECK(b.sweep.counters().unexpected == 2);
  REQUIRE(b.sweep.found().size() == 1);
  CHECK(std::string(b.sweep.found()[0].serial) == "SN42");
}

TEST_CASE("sweep: the total timeout ends it, an empty sweep is done at once") {
  std::string err;
  SweepParams p;
  p.total_timeout_ns = 300 * kMs;
  p.rate_hz = 10;
  Bench b(subnet_hosts(*parse_cidr("127.0.0.0/24", err)), p);
  b.run(10'000 * kMs);
  CHECK(b.sweep.done());
  CHECK(b.now <= 310 * kMs);
  CHECK(b.rec.sent.size() <= 4);
  Sweep empty({}, SweepParams{});
  CHECK(empty.done());
}
