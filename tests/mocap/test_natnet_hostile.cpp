// NatNetSource under hostile datagrams: junk to the data port is dropped and counted by reason
// (SourceStats: unknown_source, oversize, malformed, unexpected) and never moves a body.
// Addresses/ports used only by this file: the server and the client on 127.0.9.60 (UDP 30610
// command, 30611 data), a stranger at 127.0.9.61, an impostor on the server's IP with an
// ephemeral port. Waits are bounded loops (failure guards, not timing assertions).
#include <arpa/inet.h>
#include <sys/socket.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "skein/core/geometry.hpp"
#include "skein/mocap/natnet.hpp"
#include "skein/mocap/natnet_client.hpp"
#include "skein/sim/natnet_server.hpp"

namespace nn = skein::mocap::natnet;
namespace sim = skein::sim;
namespace core = skein::core;
using skein::mocap::PoseBuffer;

namespace {

constexpr int kCommandPort = 30610;
constexpr int kDataPort = 30611;

skein::mocap::SourceOptions lab() {
  skein::mocap::SourceOptions cfg;
  cfg.server_ip = "127.0.9.60";
  cfg.local_ip = "127.0.9.60";
  cfg.command_port = kCommandPort;
  cfg.data_port = kDataPort;
  cfg.up_axis = core::UpAxis::Z;
  return cfg;
}

sim::FrameIn frame_at(int n, double x) {
  sim::FrameIn f;
  f.frame = n;
  f.bodies = {{3, {x, 0, 1}, core::Quat::Identity(), 0.0f, true}};
  return f;
}

bool pump(sim::NatNetServer& srv, double x, const std::function<bool()>& done) {
  for (int i = 0; i < 2500; ++i) {
    srv.poll();
    if (srv.clients() > 0) srv.send_frame(frame_at(i, x));
    if (done()) return true;
    ::usleep(2000);
  }
  return false;
}

/// A UDP socket bound to ip:0 sending to the client's data port.
struct Sender {
  int fd = -1;
  explicit Sender(const char* ip) {
    fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    inet_pton(AF_INET, ip, &a.sin_addr);
    REQUIRE(::bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) == 0);
    const int sndbuf = 1 << 20;
    ::setsockopt(fd, SOL_SOCKET, SO_SNDBUF, &sndbuf, sizeof sndbuf);
  }
  ~Sender() { ::close(fd); }
  void send(const std::vector<std::uint8_t>& d) const {
    sockaddr_in to{};
    to.sin_family = AF_INET;
    to.sin_port = htons(kDataPort);
    inet_pton(AF_INET, "127.0.9.60", &to.sin_addr);
    REQUIRE(::sendto(fd, d.data(), d.size(), 0, reinterpret_cast<const sockaddr*>(&to),
                     sizeof to) == static_cast<ssize_t>(d.size()));
  }
};

}  // namespace

TEST_CASE("natnet hostile: junk on the data port is counted by reason, poses untouched",
          "[natnet][client][hostile]") {
  const auto cfg = lab();
  const nn::Version v{3, 0};
  sim::NatNetServer srv(cfg, v, {{"alpha", 3}});
  PoseBuffer buf(1);
  auto src = skein::mocap::make_natnet_source(cfg, {{"alpha", 3, 0}}, buf);
  src->start();
  REQUIRE(pump(srv, 0.5, [&] { return buf.version(0) >= 2 && src->stats().connected; }));
  const auto before = src->stats();
  CHECK(before.unknown_source == 0);
  CHECK(before.oversize == 0);

  // A well-formed frame that would move alpha to x = 9, from a stranger: unknown source.
  const std::vector<std::uint8_t> forged = sim::encode_frame(v, frame_at(99999, 9.0));
  Sender stranger("127.0.9.61");
  stranger.send(forged);
  stranger.send(std::vector<std::uint8_t>(64, 0xAB));
  // From the server's IP (the data socket checks the IP only): oversize, truncated, random,
  // an unknown message id.
  Sender impostor("127.0.9.60");
  std::vector<std::uint8_t> big(65507, 0);  // IPv4's largest UDP payload, > kMaxPacket
  REQUIRE(big.size() > nn::kMaxPacket);
  big[0] = static_cast<std::uint8_t>(nn::kFrameOfData);
  impostor.send(big);
  impostor.send(std::vector<std::uint8_t>(forged.begin(), forged.begin() + forged.size() / 2));
  impostor.send({0x01, 0x02, 0x03});
  impostor.send({99, 0, 0, 0});

  auto stats = src->stats();
  for (int i = 0; i < 2500 && (stats.unknown_source < 2 || stats.oversize < 1 ||
                               stats.malformed < before.malformed + 2 ||
                               stats.unexpected < before.unexpected + 1);
       ++i) {
    ::usleep(2000);
    stats = src->stats();
  }
  CHECK(stats.unknown_source == 2);
  CHECK(stats.oversize == 1);
  CHECK(stats.malformed == before.malformed + 2);
  CHECK(stats.unexpected == before.unexpected + 1);
  CHECK(buf.read(0).x == Approx(0.5).margin(1e-6));  // the forged pose never landed
  CHECK(buf.read(0).frame != 99999u);

  // The real server's frames still arrive.
  const auto v0 = buf.version(0);
  REQUIRE(pump(srv, 0.75, [&] { return buf.version(0) > v0 + 2; }));
  CHECK(buf.read(0).x == Approx(0.75).margin(1e-6));
  src->stop();
}
