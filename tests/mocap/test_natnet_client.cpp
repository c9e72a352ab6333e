// NatNetSource against an in-test server (the sim's NatNetServer) on 127.0.0.60. Each test case
// uses its own ports (30510/30511, 30520/30521, 30530/30531, 30540/30541, 30551) so that ctest -j
// can run them side by side; multicast uses group 239.255.42.60 on the loopback interface.
// Waits are bounded loops that end as soon as the awaited event happened (failure guards, not
// timing assertions).
#include <arpa/inet.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <catch2/catch.hpp>
#include <cmath>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "natnet_pump.hpp"
#include "skein/core/geometry.hpp"
#include "skein/mocap/natnet.hpp"
#include "skein/mocap/natnet_client.hpp"
#include "skein/sim/natnet_server.hpp"

namespace nn = skein::mocap::natnet;
namespace sim = skein::sim;
namespace core = skein::core;
using skein::mocap::BodyBinding;
using skein::mocap::PoseBuffer;

namespace {

skein::mocap::SourceOptions lab(int command_port) {
  skein::mocap::SourceOptions cfg;
  cfg.server_ip = "127.0.0.60";
  cfg.local_ip = "127.0.0.60";
  cfg.command_port = command_port;
  cfg.data_port = command_port + 1;
  cfg.up_axis = core::UpAxis::Y;
  return cfg;
}

using skein::sim::test::pump;

sim::FrameIn three_bodies(int n, std::uint64_t clock_hz, std::uint64_t now_ticks) {
  sim::FrameIn f;
  f.frame = 500 + n;
  // Y-up world: alpha at (1, 2, 3) yawed 0.5 rad about the up axis (+y).
  sim::NatNetFrameBody a;
  a.id = 3;
  a.position = {1.0, 2.0, 3.0};
  a.orientation = core::Quat(Eigen::AngleAxisd(0.5, core::Vec3::UnitY()));
  sim::NatNetFrameBody b;
  b.id = 5;
  b.position = {-1.0, 0.5, 0.0};
  sim::NatNetFrameBody c;
  c.id = 8;
  c.valid = false;  // tracking lost
  sim::NatNetFrameBody u;
  u.id = 99;  // in no binding
  f.bodies = {a, b, c, u};
  f.transmit = now_ticks;
  f.mid_exposure = now_ticks - clock_hz * 4 / 1000;  // Motive says: 4 ms latency
  f.data_received = now_ticks - clock_hz / 1000;
  return f;
}

}  // namespace

TEST_CASE("natnet client: handshake, names, Y-up, latency, lost bodies, every version",
          "[natnet][client]") {
  for (const nn::Version v :
       {nn::Version{3, 0}, nn::Version{3, 1}, nn::Version{4, 0}, nn::Version{4, 1}}) {
    INFO("version " << v.major << "." << v.minor);
    const auto cfg = lab(30510);
    sim::NatNetServer srv(cfg, v, {{"alpha", 3}, {"beta", 5}, {"gamma", 8}});
    PoseBuffer buf(4);
    auto src = skein::mocap::make_natnet_source(
        cfg, {{"alpha", -1, 0}, {"beta", 5, 1}, {"gamma", -1, 2}}, buf);
    std::atomic<int> frames_cb{0};
    src->set_on_frame([&](std::int64_t) { frames_cb.fetch_add(1); });
    src->start();
    const bool ok = pump(
        srv, [&](int n) { return three_bodies(n, srv.clock_hz(), srv.ticks()); },
        [&] { return buf.version(0) >= 3 && buf.version(2) >= 1 && buf.version(1) >= 1; });
    REQUIRE(ok);
    src->stop();

    const auto a = buf.read(0);
    CHECK(a.valid);
    CHECK(a.x == Approx(1.0).margin(1e-6));  // (x, y, z)_Y -> (x, -z, y)_Z
    CHECK(a.y == Approx(-3.0).margin(1e-6));
    CHECK(a.z == Approx(2.0).margin(1e-6));
    const core::Quat qa(a.qw, a.qx, a.qy, a.qz);
    CHECK(core::yaw_of(qa) == Approx(0.5).margin(1e-6));
    CHECK(a.frame >= 500);
    // capture = receive - Motive's latency (transmit - midExposure) / clock = 4 ms.
    CHECK(a.receive_ns - a.capture_ns == Approx(4'000'000).margin(1000));

    const auto b = buf.read(1);
    CHECK(b.valid);
    CHECK(b.x == Approx(-1.0).margin(1e-6));
    CHECK(b.z == Approx(0.5).margin(1e-6));

    const auto c = buf.read(2);  // tracking lost: written, flagged, timestamps kept
    CHECK_FALSE(c.valid);
    CHECK(c.receive_ns > 0);
    CHECK(c.frame >= 500);
    CHECK(buf.version(3) == 0);  // nothing bound there

    const auto st = src->stats();
    CHECK(st.protocol == "natnet " + std::to_string(v.major) + "." + std::to_string(v.minor));
    CHECK(st.connected);
    CHECK(st.frames >= 3);
    CHECK(st.malformed == 0);
    CHECK(st.unknown_body >= 1);  // id 99
    REQUIRE(st.bodies.size() == 3);
    CHECK(st.bodies[0].name == "alpha");
    CHECK(st.bodies[0].samples >= 3);
    CHECK(st.bodies[0].invalid == 0);
    CHECK(st.bodies[0].latency_ms == Approx(4.0).margin(0.01));
    CHECK(st.bodies[0].max_latency_ms >= st.bodies[0].latency_ms - 1e-9);
    CHECK(st.bodies[0].rate_hz > 0.0);
    CHECK(st.bodies[2].samples == 0);
    CHECK(st.bodies[2].invalid >= 1);
    CHECK(frames_cb.load() >= 3);
  }
}

TEST_CASE("natnet client: frames on the data port, malformed datagrams counted",
          "[natnet][client]") {
  const auto cfg = lab(30520);
  sim::NatNetServer srv(cfg, {3, 0}, {{"alpha", 3}});
  PoseBuffer buf(1);
  auto src = skein::mocap::make_natnet_source(cfg, {{"alpha", 3, 0}}, buf);
  src->start();
  // Handshake only (no frames from the server itself).
  REQUIRE(
      pump(srv, nullptr, [&] { return srv.clients() > 0 && src->stats().protocol != "natnet"; }));

  const int raw = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(30521);
  inet_pton(AF_INET, "127.0.0.60", &to.sin_addr);
  sockaddr_in from = to;  // the server's IP: the client drops data from other addresses
  from.sin_port = 0;
  REQUIRE(::bind(raw, reinterpret_cast<sockaddr*>(&from), sizeof from) == 0);
  const std::uint8_t junk[] = {7, 0, 200, 0, 1, 2, 3};  // nDataBytes lies
  ::sendto(raw, junk, sizeof junk, 0, reinterpret_cast<sockaddr*>(&to), sizeof to);
  sim::FrameIn f;
  f.frame = 42;
  f.bodies = {{3, {0.0, 1.0, 0.0}, core::Quat::Identity(), 0.0f, true}};
  const auto pkt = sim::encode_frame({3, 0}, f);
  ::sendto(raw, pkt.data(), pkt.size(), 0, reinterpret_cast<sockaddr*>(&to), sizeof to);
  REQUIRE(pump(srv, nullptr, [&] { return buf.version(0) >= 1 && src->stats().malformed >= 1; }));
  ::close(raw);
  src->stop();
  const auto s = buf.read(0);
  CHECK(s.frame == 42);
  CHECK(s.z == Approx(1.0).margin(1e-6));  // Y-up 1 m up is Z-up 1 m up
  CHECK(s.capture_ns == s.receive_ns);     // no Motive timestamps: no latency estimate
  CHECK(src->stats().malformed == 1);
}

TEST_CASE("natnet client: re-CONNECT after 2 s without frames", "[natnet][client]") {
  const auto cfg = lab(30530);
  sim::NatNetServer srv(cfg, {4, 1}, {{"alpha", 3}});
  PoseBuffer buf(1);
  auto src = skein::mocap::make_natnet_source(cfg, {{"alpha", -1, 0}}, buf);
  src->start();
  auto frame = [&](int n) {
    sim::FrameIn f;
    f.frame = n;
    f.bodies = {{3, {0, 0, 0}, core::Quat::Identity(), 0.0f, true}};
    return f;
  };
  REQUIRE(pump(srv, frame, [&] { return buf.version(0) >= 2; }));
  // Silence: the server keeps answering commands but sends no frames.
  REQUIRE(pump(
      srv, nullptr, [&] { return src->stats().reconnects >= 1; }, 3000));
  CHECK_FALSE(src->stats().connected);
  const auto before = buf.version(0);
  REQUIRE(pump(srv, frame, [&] { return buf.version(0) > before && src->stats().connected; }));
  src->stop();
  src->stop();  // idempotent
  CHECK(src->stats().reconnects >= 1);
}

TEST_CASE("natnet client: multicast on an explicit interface", "[natnet][client]") {
  auto cfg = lab(30540);
  cfg.multicast = true;
  cfg.multicast_group = "239.255.42.60";
  cfg.multicast_interface = "127.0.0.1";
  PoseBuffer buf(1);
  std::unique_ptr<sim::NatNetServer> srv;
  auto src = skein::mocap::make_natnet_source(cfg, {{"alpha", 3, 0}}, buf);
  try {
    srv = std::make_unique<sim::NatNetServer>(cfg, nn::Version{3, 0},
                                              std::vector<sim::NatNetModel>{{"alpha", 3}});
    src->start();
  } catch (const std::runtime_error& e) {
    WARN("SKIPPED: multicast not available on loopback here: " << e.what());
    return;
  }
  auto frame = [&](int n) {
    sim::FrameIn f;
    f.frame = n;
    f.bodies = {{3, {0.5, 0, 0}, core::Quat::Identity(), 0.0f, true}};
    return f;
  };
  const bool got = pump(*srv, frame, [&] { return buf.version(0) >= 2; });
  src->stop();
  if (!got) {
    WARN("SKIPPED: multicast datagrams are not looped back on this host");
    return;
  }
  CHECK(buf.read(0).x == Approx(0.5).margin(1e-6));
  CHECK(src->stats().frames >= 2);
}

TEST_CASE("natnet client: bad config and busy ports are clear errors", "[natnet][client]") {
  PoseBuffer buf(1);
  auto cfg = lab(30550);
  cfg.server_ip = "not-an-ip";
  CHECK_THROWS_WITH(skein::mocap::make_natnet_source(cfg, {}, buf),
                    Catch::Contains("mocap.server_ip"));

  cfg = lab(30550);  // data port 30551 held by a socket without SO_REUSEADDR
  const int holder = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(30551);
  inet_pton(AF_INET, "127.0.0.60", &a.sin_addr);
  REQUIRE(::bind(holder, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0);
  auto src = skein::mocap::make_natnet_source(cfg, {}, buf);
  CHECK_THROWS_WITH(src->start(), Catch::Contains("30551"));
  ::close(holder);
}
