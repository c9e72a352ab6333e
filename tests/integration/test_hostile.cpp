// Hostile traffic during a flight (issue #8): floods and junk on every port skeind listens on,
// from loopback addresses that are no drone (127.0.0.200/201), from a drone's and the mocap
// server's IP on another port, and on the control socket. The flight must be unaffected (the
// formation bound of test_flight, nobody lands early, the mission completes), every junk class
// must show in its counter, and `skeinctl status` must answer throughout.
//
// Addresses: the sim's lab from config/sim.yaml (drones 127.0.0.11..13:8889, mocap 127.0.0.2,
// daemon 127.0.0.1:9889 commands, :8890 state, :1511 mocap data); flooders bind 127.0.0.200,
// 127.0.0.201, 127.0.0.11 and 127.0.0.2 on ephemeral ports. Loopback only.
#include <arpa/inet.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <atomic>
#include <catch2/catch.hpp>
#include <cerrno>
#include <cstring>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "lab.hpp"

using namespace std::chrono_literals;
using skein::itest::Lab;
using skein::itest::wait_until;

namespace {

/// A UDP socket bound to ip:0.
class Udp {
 public:
  explicit Udp(const char* ip) {
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    ::inet_pton(AF_INET, ip, &a.sin_addr);
    ok_ = fd_ >= 0 && ::bind(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) == 0;
    const int sndbuf = 1 << 21;
    if (ok_) ::setsockopt(fd_, SOL_SOCKET, SO_SNDBUF, &sndbuf, sizeof sndbuf);
  }
  ~Udp() {
    if (fd_ >= 0) ::close(fd_);
  }
  bool ok() const { return ok_; }
  void send(const std::string& d, int port) const {
    sockaddr_in to{};
    to.sin_family = AF_INET;
    to.sin_port = htons(static_cast<std::uint16_t>(port));
    ::inet_pton(AF_INET, "127.0.0.1", &to.sin_addr);
    (void)::sendto(fd_, d.data(), d.size(), MSG_DONTWAIT, reinterpret_cast<const sockaddr*>(&to),
                   sizeof to);
  }

 private:
  int fd_ = -1;
  bool ok_ = false;
};

int unix_connect(const std::string& path) {
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  std::strncpy(a.sun_path, path.c_str(), sizeof(a.sun_path) - 1);
  if (fd >= 0 && ::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0) return fd;
  if (fd >= 0) ::close(fd);
  return -1;
}

void send_all(int fd, const std::string& s) {
  (void)::send(fd, s.data(), s.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
}

std::string random_bytes(std::mt19937& rng, std::size_t n) {
  std::string s(n, '\0');
  for (char& c : s) c = static_cast<char>(rng() & 0xff);
  return s;
}

/// Everything a flooder sends, until `stop`. Paced (~1 burst / 5 ms) so it floods the ports, not
/// the two shared cores the flight needs.
struct Flood {
  std::atomic<bool> stop{false};
  std::atomic<std::uint64_t> bursts{0};
  std::atomic<bool> sockets_ok{false};  // Catch2 v2 assertions are for the main thread only
  std::thread udp_thread, ctl_thread;

  Flood(int cmd_port, int state_port, int mocap_data_port, const std::string& sock) {
    udp_thread = std::thread([=, this] {
      std::mt19937 rng(8);
      Udp stranger("127.0.0.200"), stranger2("127.0.0.201");
      Udp drone_ip("127.0.0.11");  // uav1's IP, not its port 8889: a reply impostor
      Udp mocap_ip("127.0.0.2");   // the mocap server's IP, not its port
      const std::string big(65000, 'h');
      const std::string spoof_state = "mid:-1;x:0;y:0;z:0;pitch:0;roll:0;yaw:90;tof:10;h:0;bat:3;";
      std::string nat_big(65507, '\0');  // > NatNet's largest packet (65503)
      nat_big[0] = 7;
      const std::string nat_truncated("\x07\x00\x64\x00\x01\x00\x00\x00", 8);  // says 100 bytes
      const std::string nat_unknown_id("\x63\x00\x00\x00", 4);                 // id 99, empty
      while (!stop.load()) {
        for (const Udp* u : {&stranger, &stranger2}) {
          u->send(random_bytes(rng, 1 + rng() % 1400), state_port);
          u->send(random_bytes(rng, 1 + rng() % 200), cmd_port);
          u->send(spoof_state, state_port);
          u->send("ok", cmd_port);
          u->send(spoof_state.substr(0, rng() % spoof_state.size()), state_port);  // truncated
          u->send(random_bytes(rng, 1 + rng() % 600), mocap_data_port);
        }
        // (State from a drone's own IP is that drone's state, whatever the port: the firmware's
        // state source port is not documented, so only replies are checked by port.)
        drone_ip.send("error", cmd_port);
        if (bursts % 10 == 0) {
          stranger.send(big, state_port);
          stranger2.send(big, cmd_port);
          mocap_ip.send(nat_big, mocap_data_port);
        }
        mocap_ip.send(nat_truncated, mocap_data_port);
        mocap_ip.send(nat_unknown_id, mocap_data_port);
        mocap_ip.send(random_bytes(rng, 4 + rng() % 300), mocap_data_port);
        bursts.fetch_add(1);
        std::this_thread::sleep_for(5ms);
      }
      sockets_ok = stranger.ok() && stranger2.ok() && drone_ip.ok() && mocap_ip.ok();
    });
    ctl_thread = std::thread([=, this] {
      std::mt19937 rng(11);
      std::vector<int> idle;  // held open, never speaking
      for (int i = 0; i < 40; ++i)
        if (const int fd = unix_connect(sock); fd >= 0) idle.push_back(fd);
      int junk = -1;
      int round = 0;
      while (!stop.load()) {
        if (junk < 0) junk = unix_connect(sock);
        if (junk >= 0) {
          std::string line = random_bytes(rng, 1 + rng() % 100);
          for (char& c : line)
            if (c == '\n') c = ' ';
          send_all(junk, line + "\n");
          send_all(junk, "{\"cmd\":\"fly\",\"speed\":11}\n");
          send_all(junk, "{\"cmd\":\"status\"\n");  // cut off
          send_all(junk, "[1,2]\n");                // JSON, but no request object
          char drain[8192];
          ssize_t n = 0;
          while ((n = ::recv(junk, drain, sizeof drain, MSG_DONTWAIT)) > 0) {
          }
          if (n == 0 || (n < 0 && errno != EAGAIN)) {  // refused (too many clients) or evicted
            ::close(junk);
            junk = -1;
          }
        }
        if (++round % 20 == 0) {  // an over-long line on its own connection: refused, closed
          if (const int fd = unix_connect(sock); fd >= 0) {
            send_all(fd, std::string(10000, 'x'));
            pollfd p{fd, POLLIN, 0};
            if (::poll(&p, 1, 1000) == 1) {  // the refusal (or EOF when not admitted)
              char drain[8192];
              (void)::recv(fd, drain, sizeof drain, MSG_DONTWAIT);
            }
            ::close(fd);
          }
        }
        std::this_thread::sleep_for(20ms);
      }
      if (junk >= 0) ::close(junk);
      for (int fd : idle) ::close(fd);
    });
  }
  void finish() {
    stop = true;
    if (udp_thread.joinable()) udp_thread.join();
    if (ctl_thread.joinable()) ctl_thread.join();
  }
  ~Flood() { finish(); }
};

std::uint64_t counter(const nlohmann::json& st, const char* name) {
  if (!st.contains("counters") || !st["counters"].contains(name)) return 0;
  return st["counters"][name].get<std::uint64_t>();
}

}  // namespace

TEST_CASE("hostile: floods and junk on every port during a flight change nothing but counters") {
  Lab lab("natnet");
  INFO("skeind log:\n" << lab.daemon->err());
  REQUIRE(lab.ctl("start") == 0);
  REQUIRE(lab.wait_state("flying", 60s));
  const std::string formation = lab.cfg.default_formation;
  double err = 1e9;
  wait_until([&] { return (err = lab.slot_error(formation)) < 0.25; }, 20s, 500ms);
  INFO("slot error before the flood: " << err);
  REQUIRE(err < 0.25);
  const auto before = lab.status();
  REQUIRE(before.contains("counters"));

  Flood flood(lab.cfg.tello.command_local_port, lab.cfg.tello.state_port, lab.cfg.mocap.data_port,
              lab.sock());
  double worst = 0;
  int answered = 0, asked = 0;
  bool human_shows_drops = false;
  std::string flights;
  const auto end = std::chrono::steady_clock::now() + 12s;
  while (std::chrono::steady_clock::now() < end) {
    std::this_thread::sleep_for(500ms);
    worst = std::max(worst, lab.slot_error(formation));
    for (const auto& [name, rows] : skein::itest::read_gt(lab.gt()))
      if (rows.empty() || rows.back().z < 0.5) flights += name + " low in the ground truth\n";
    const auto st = lab.status();  // skeinctl --json status during the flood
    ++asked;
    if (!st.contains("drones")) continue;
    ++answered;
    CHECK(st["state"] == "flying");
    for (const auto& d : st["drones"]) {
      if (d.value("flight", "") != "flying") flights += d.dump() + "\n";
      CHECK(d.value("battery", -1) > 10);  // the spoofed bat:3 never landed
    }
    if (asked % 4 == 0) {  // the human form too
      const int rc = lab.ctl("status");
      CHECK(rc == 0);
      human_shows_drops =
          human_shows_drops || (lab.last_ctl.find("tello_unknown_source=") != std::string::npos &&
                                lab.last_ctl.find("control_malformed_json=") != std::string::npos);
    }
  }
  flood.finish();
  CHECK(flood.sockets_ok);
  INFO("bursts sent: " << flood.bursts.load() << "; status answered " << answered << "/" << asked);
  INFO("drones not flying during the flood:\n" << flights);
  CHECK(flights.empty());
  CHECK(answered == asked);
  CHECK(human_shows_drops);
  INFO("worst slot error during the flood: " << worst);
  CHECK(worst < 0.25);

  // Every junk class in its counter (counters are published every ~20 ms: bounded wait).
  nlohmann::json st;
  const char* const grown[] = {
      "tello_unknown_source", "tello_wrong_port",       "tello_oversize",
      "mocap_unknown_source", "mocap_oversize",         "mocap_malformed",
      "mocap_unexpected",     "control_malformed_json", "control_unknown_cmd",
      "control_bad_request",  "control_line_too_long"};
  wait_until(
      [&] {
        st = lab.status();
        for (const char* k : grown)
          if (counter(st, k) <= counter(before, k)) return false;
        return true;
      },
      10s, 250ms);
  INFO("counters after the flood: " << st["counters"].dump());
  for (const char* k : grown) {
    INFO(k);
    CHECK(counter(st, k) > counter(before, k));
  }
  // 40 idle connections against max 16: refused or evicted.
  CHECK(counter(st, "control_too_many_clients") + counter(st, "control_evicted_idle") > 0);
  // Nothing reached a drone's parser: no new garbage or bad state, no stale replies.
  CHECK(counter(st, "tello_garbage") == counter(before, "tello_garbage"));
  CHECK(counter(st, "tello_stale_replies") == counter(before, "tello_stale_replies"));
  CHECK(counter(st, "tello_empty") == counter(before, "tello_empty"));

  // The mission completes.
  REQUIRE(lab.ctl("stop") == 0);
  REQUIRE(lab.wait_state("idle", 60s));
  CHECK(wait_until([&] { return lab.all_landed_in_gt(); }, 15s));
}
