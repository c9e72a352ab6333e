// The sim's NatNet encoders and server. Pins: SERVERINFO fields at the documented offsets and
// equal to the real capture's; a 3.0 frame equal byte for byte to Motive's real frame (content
// read from the capture at hand-written offsets); 4.1 byte counts at hand-computed offsets.
// Round trips (encoder -> decoder) for every version come last: alone they would prove nothing.
// Sockets: the server binds 127.0.0.61:30610 and :30630 (used by no other test); the client is
// ephemeral.
#include <arpa/inet.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <memory>
#include <string>
#include <vector>

#include "skein/mocap/natnet.hpp"
#include "skein/sim/faults.hpp"
#include "skein/sim/natnet_server.hpp"

namespace nn = skein::mocap::natnet;
namespace sim = skein::sim;

namespace {

std::vector<std::uint8_t> load(const std::string& name) {
  std::ifstream f(std::string(SKEIN_SHARED_DIR) + "/natnet-captures/" + name, std::ios::binary);
  if (!f) return {};
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

template <class T>
T at(const std::vector<std::uint8_t>& p, std::size_t off) {
  T v;
  REQUIRE(off + sizeof(T) <= p.size());
  std::memcpy(&v, p.data() + off, sizeof(T));
  return v;
}

const nn::Version kVersions[] = {{3, 0}, {3, 1}, {4, 0}, {4, 1}};

}  // namespace

TEST_CASE("natnet server: SERVERINFO layout and the real capture", "[natnet][server]") {
  sim::ServerInfoIn in;
  in.name = "Motive";
  in.app_version = {2, 1, 0, 0};
  in.version = {3, 0};
  in.clock_hz = 3312787;
  in.data_port = 1511;
  in.multicast = true;
  in.multicast_group = {239, 255, 42, 99};
  const auto p = sim::encode_server_info(in);
  REQUIRE(p.size() == 4 + 279);
  CHECK(at<std::uint16_t>(p, 0) == 1);
  CHECK(at<std::uint16_t>(p, 2) == 279);
  CHECK(std::string(reinterpret_cast<const char*>(p.data() + 4)) == "Motive");
  CHECK(p[4 + 256] == 2);
  CHECK(p[4 + 257] == 1);
  CHECK(p[4 + 260] == 3);
  CHECK(p[4 + 261] == 0);
  CHECK(at<std::uint64_t>(p, 4 + 264) == 3312787u);
  CHECK(at<std::uint16_t>(p, 4 + 272) == 1511);
  CHECK(p[4 + 274] == 1);
  CHECK(p[4 + 275] == 239);
  CHECK(p[4 + 278] == 99);

  const auto real = load("serverinfo_packet_v3.bin");
  if (real.empty()) {
    WARN("SKIPPED: natnet-captures absent; comparison with the real SERVERINFO not run");
    return;
  }
  REQUIRE(real.size() == p.size());
  // Motive leaves stale bytes after the name's NUL; everything from the version on is equal.
  CHECK(std::vector<std::uint8_t>(p.begin(), p.begin() + 4 + 7) ==
        std::vector<std::uint8_t>(real.begin(), real.begin() + 4 + 7));
  CHECK(std::vector<std::uint8_t>(p.begin() + 4 + 256, p.end()) ==
        std::vector<std::uint8_t>(real.begin() + 4 + 256, real.end()));
}

TEST_CASE("natnet server: 3.0 frame equals Motive's real frame byte for byte", "[natnet][server]") {
  const auto real = load("mocapframe_packet_v3.bin");
  if (real.empty()) {
    WARN("SKIPPED: natnet-captures absent");
    return;
  }
  REQUIRE(real.size() == 336);
  // Offsets written by hand from the 3.0 layout: frame 4, marker sets 8 (0), unlabeled 12 (5,
  // xyz from 16), rigid bodies 76 (1, body at 80..118), skeletons 118 (0), labeled 122 (6 x 26
  // from 126), force plates 282, devices 286, timecode 290, sub 294, timestamp 298,
  // midExposure 306, dataReceived 314, transmit 322, frameParams 330, endOfData 332.
  REQUIRE(at<std::int32_t>(real, 8) == 0);
  REQUIRE(at<std::int32_t>(real, 12) == 5);
  REQUIRE(at<std::int32_t>(real, 76) == 1);
  REQUIRE(at<std::int32_t>(real, 118) == 0);
  REQUIRE(at<std::int32_t>(real, 122) == 6);
  REQUIRE(at<std::int32_t>(real, 282) == 0);
  REQUIRE(at<std::int32_t>(real, 286) == 0);
  sim::FrameIn f;
  f.frame = at<std::int32_t>(real, 4);
  for (int i = 0; i < 5; ++i)
    f.unlabeled.push_back(
        {at<float>(real, 16 + 12 * i), at<float>(real, 20 + 12 * i), at<float>(real, 24 + 12 * i)});
  sim::NatNetFrameBody b;
  b.id = at<std::int32_t>(real, 80);
  b.position = {at<float>(real, 84), at<float>(real, 88), at<float>(real, 92)};
  b.orientation = skein::core::Quat(at<float>(real, 108), at<float>(real, 96), at<float>(real, 100),
                                    at<float>(real, 104));
  b.mean_error = at<float>(real, 112);
  b.valid = at<std::int16_t>(real, 116) == 1;
  REQUIRE(b.valid);
  f.bodies.push_back(b);
  for (int i = 0; i < 6; ++i) {
    const std::size_t o = 126 + 26 * static_cast<std::size_t>(i);
    sim::NatNetLabeledMarker m;
    m.id = at<std::int32_t>(real, o);
    m.position = {at<float>(real, o + 4), at<float>(real, o + 8), at<float>(real, o + 12)};
    m.size = at<float>(real, o + 16);
    m.params = at<std::int16_t>(real, o + 20);
    m.residual = at<float>(real, o + 22);
    f.labeled.push_back(m);
  }
  f.timecode = at<std::uint32_t>(real, 290);
  f.timecode_sub = at<std::uint32_t>(real, 294);
  f.timestamp = at<double>(real, 298);
  f.mid_exposure = at<std::uint64_t>(real, 306);
  f.data_received = at<std::uint64_t>(real, 314);
  f.transmit = at<std::uint64_t>(real, 322);
  f.frame_params = at<std::int16_t>(real, 330);
  CHECK(f.frame == 162734);
  const auto enc = sim::encode_frame({3, 0}, f);
  CHECK(enc == real);
}

TEST_CASE("natnet server: 4.1 frame byte counts at hand-computed offsets", "[natnet][server]") {
  sim::FrameIn f;
  f.frame = 77;
  sim::NatNetFrameBody b;
  b.id = 3;
  b.position = {1, 2, 3};
  f.bodies = {b, b};
  f.bodies[1].id = 4;
  f.bodies[1].valid = false;
  f.timestamp = 2.5;
  f.mid_exposure = 10;
  f.data_received = 20;
  f.transmit = 30;
  f.precision_secs = 40;
  f.precision_frac = 50;
  f.frame_params = 3;
  const auto p = sim::encode_frame({4, 1}, f);
  REQUIRE(p.size() == 202);
  CHECK(at<std::uint16_t>(p, 2) == 198);
  CHECK(at<std::int32_t>(p, 4) == 77);
  CHECK(at<std::int32_t>(p, 8) == 0);    // marker sets
  CHECK(at<std::int32_t>(p, 12) == 0);   //   byteCount
  CHECK(at<std::int32_t>(p, 16) == 0);   // unlabeled
  CHECK(at<std::int32_t>(p, 20) == 0);   //   byteCount
  CHECK(at<std::int32_t>(p, 24) == 2);   // rigid bodies
  CHECK(at<std::int32_t>(p, 28) == 76);  //   byteCount = 2 x 38
  CHECK(at<std::int32_t>(p, 32) == 3);
  CHECK(at<float>(p, 40) == 2.0f);
  CHECK(at<std::int16_t>(p, 32 + 36) == 1);
  CHECK(at<std::int32_t>(p, 70) == 4);
  CHECK(at<std::int16_t>(p, 70 + 36) == 0);
  for (std::size_t o = 108; o < 148; o += 4) CHECK(at<std::int32_t>(p, o) == 0);  // 5 empty blocks
  CHECK(at<double>(p, 156) == 2.5);
  CHECK(at<std::uint64_t>(p, 164) == 10u);
  CHECK(at<std::uint64_t>(p, 180) == 30u);
  CHECK(at<std::uint32_t>(p, 188) == 40u);
  CHECK(at<std::uint32_t>(p, 192) == 50u);
  CHECK(at<std::int16_t>(p, 196) == 3);
  CHECK(at<std::int16_t>(p, p.size() - 6) == 3);  // frameParams at nDataBytes - 6 of the payload
  CHECK(at<std::int32_t>(p, 198) == 0);

  // With content in every optional block the byte counts still match the block sizes.
  f.marker_sets = {{"abc", {{1, 2, 3}, {4, 5, 6}}}};
  f.unlabeled = {{7, 8, 9}};
  f.labeled = {{(2 << 16) | 1, {1, 1, 1}, 0.01f, 1, 0.0f}};
  const auto q = sim::encode_frame({4, 1}, f);
  CHECK(at<std::int32_t>(q, 12) == 4 + 4 + 24);  // "abc\0", nMarkers, 2 x xyz
  CHECK(at<std::int32_t>(q, 8 + 8 + 32 + 4) == 12);
}

TEST_CASE("natnet server: MODELDEF 4.1 sizeInBytes and 3.0 layout", "[natnet][server]") {
  const std::vector<sim::NatNetModel> models = {{"uav1", 11}, {"leader", 12}};
  const auto p30 = sim::encode_model_def({3, 0}, models);
  CHECK(at<std::int32_t>(p30, 4) == 2);
  CHECK(at<std::int32_t>(p30, 8) == 1);  // type rigid body
  CHECK(std::string(reinterpret_cast<const char*>(p30.data() + 12)) == "uav1");
  CHECK(at<std::int32_t>(p30, 17) == 11);
  CHECK(at<std::int32_t>(p30, 21) == -1);
  CHECK(at<std::int32_t>(p30, 37) == 0);  // nMarkers
  const auto p41 = sim::encode_model_def({4, 1}, models);
  CHECK(at<std::int32_t>(p41, 12) == 5 + 4 + 4 + 12 + 4);  // sizeInBytes of "uav1"
  CHECK(p41.size() == p30.size() + 2 * 4);
}

TEST_CASE("natnet server: encoder -> decoder round trip for every version", "[natnet][server]") {
  for (const nn::Version v : kVersions) {
    INFO("version " << v.major << "." << v.minor);
    sim::FrameIn f;
    f.frame = 1234;
    for (int i = 0; i < 5; ++i) {
      sim::NatNetFrameBody b;
      b.id = 100 + i;
      b.position = {0.25 * i, -0.5 * i, 1.0};
      b.orientation = skein::core::Quat(0.5, 0.5, -0.5, 0.5);
      b.mean_error = 0.001f * static_cast<float>(i);
      b.valid = i != 2;
      f.bodies.push_back(b);
    }
    f.labeled = {{(100 << 16) | 1, {1, 2, 3}, 0.02f, 1, 0.5f}};
    f.marker_sets = {{"m", {{1, 2, 3}}}};
    f.timestamp = 7.75;
    f.mid_exposure = 1000;
    f.transmit = 1500;
    const auto p = sim::encode_frame(v, f);
    auto d = std::make_unique<nn::Frame>();
    const nn::Error e = nn::decode_frame(p, v, *d);
    INFO(e.message());
    REQUIRE_FALSE(e);
    CHECK(d->frame_number == 1234);
    REQUIRE(d->n_bodies == 5);
    for (std::size_t i = 0; i < 5; ++i) {
      CHECK(d->bodies[i].id == static_cast<int>(100 + i));
      CHECK(d->bodies[i].x == static_cast<float>(0.25 * static_cast<double>(i)));
      CHECK(d->bodies[i].qy == -0.5f);
      CHECK(d->bodies[i].tracking_valid() == (i != 2));
    }
    REQUIRE(d->n_labeled == 1);
    CHECK(d->labeled[0].occluded());
    CHECK(d->timestamp == 7.75);
    CHECK(d->system_latency_s(1000) == Approx(0.5));

    nn::ModelDef md;
    REQUIRE_FALSE(nn::decode_model_def(sim::encode_model_def(v, {{"a", 1}, {"b", 2}}), v, md));
    REQUIRE(md.rigid_bodies.size() == 2);
    CHECK(md.rigid_bodies[1].name == "b");
    CHECK(md.rigid_bodies[1].id == 2);
  }
  CHECK_THROWS_AS(sim::encode_frame({2, 9}, {}), std::invalid_argument);
}

namespace {
// A raw UDP client socket on 127.0.0.1 (ephemeral port) for talking to the server.
struct RawClient {
  int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in server{};
  explicit RawClient(int port) {
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    REQUIRE(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0);
    server.sin_family = AF_INET;
    server.sin_port = htons(static_cast<std::uint16_t>(port));
    inet_pton(AF_INET, "127.0.0.61", &server.sin_addr);
  }
  ~RawClient() { ::close(fd); }
  void send(const std::vector<std::uint8_t>& p) {
    ::sendto(fd, p.data(), p.size(), 0, reinterpret_cast<sockaddr*>(&server), sizeof server);
  }
  // Pumps the server until a datagram arrives (bounded: ~2 s as a failure guard, not a timing
  // assertion).
  std::vector<std::uint8_t> recv(sim::NatNetServer& srv) {
    for (int i = 0; i < 400; ++i) {
      srv.poll();
      pollfd p{fd, POLLIN, 0};
      if (::poll(&p, 1, 5) == 1) {
        std::vector<std::uint8_t> b(70000);
        const ssize_t n = ::recv(fd, b.data(), b.size(), 0);
        b.resize(n > 0 ? static_cast<std::size_t>(n) : 0);
        return b;
      }
    }
    return {};
  }
};
}  // namespace

TEST_CASE("natnet server: command socket answers and serves unicast clients", "[natnet][server]") {
  skein::mocap::SourceOptions cfg;
  cfg.server_ip = "127.0.0.61";
  cfg.command_port = 30610;
  cfg.data_port = 30611;
  sim::NatNetServer srv(cfg, {4, 1}, {{"uav1", 3}});
  RawClient c(30610);

  // A strict server: CONNECT with a bare "Ping" payload is not answered (and counted) ...
  c.send({0, 0, 5, 0, 'P', 'i', 'n', 'g', 0});
  CHECK(c.recv(srv).empty());
  CHECK(srv.short_connects() == 1);
  CHECK(srv.clients() == 0);
  // ... the full sender record is.
  c.send(nn::encode_connect({"NatNetLib", {3, 0, 0, 0}, {3, 0, 0, 0}}));
  auto r = c.recv(srv);
  nn::ServerInfo si;
  REQUIRE_FALSE(nn::decode_server_info(r, si));
  CHECK(si.version() == nn::Version{4, 1});
  CHECK(si.data_port == 30611);
  CHECK(si.clock_hz == srv.clock_hz());
  CHECK(srv.clients() == 1);

  c.send({4, 0, 0, 0});
  r = c.recv(srv);
  nn::ModelDef md;
  REQUIRE_FALSE(nn::decode_model_def(r, {4, 1}, md));
  REQUIRE(md.rigid_bodies.size() == 1);
  CHECK(md.rigid_bodies[0].name == "uav1");

  c.send({12, 0, 8, 0, 1, 2, 3, 4, 5, 6, 7, 8});  // ECHOREQUEST
  r = c.recv(srv);
  REQUIRE(r.size() == 20);
  CHECK(at<std::uint16_t>(r, 0) == 13);
  CHECK(at<std::uint16_t>(r, 2) == 16);
  CHECK(std::vector<std::uint8_t>(r.begin() + 4, r.begin() + 12) ==
        std::vector<std::uint8_t>{1, 2, 3, 4, 5, 6, 7, 8});

  c.send({77, 0, 0, 0});  // unknown request
  r = c.recv(srv);
  REQUIRE(r.size() == 4);
  CHECK(at<std::uint16_t>(r, 0) == 100);

  c.send({1, 2, 3});  // malformed: counted, no reply
  srv.poll();

  sim::FrameIn f;
  f.frame = 9;
  f.bodies = {{3, {1, 2, 3}, skein::core::Quat::Identity(), 0.0f, true}};
  srv.send_frame(f);
  r = c.recv(srv);
  auto d = std::make_unique<nn::Frame>();
  REQUIRE_FALSE(nn::decode_frame(r, {4, 1}, *d));
  CHECK(d->frame_number == 9);
  CHECK(d->transmit != 0);  // transmit 0 -> stamped "now"
  CHECK(srv.malformed() == 1);

  // Keepalives refresh; 10 s of silence expires the client (injected clock).
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  const std::int64_t now = static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
  srv.poll(now + 9'000'000'000);
  CHECK(srv.clients() == 1);
  c.send({10, 0, 0, 0});
  for (int i = 0; i < 200 && srv.clients() == 1; ++i) {
    ::usleep(1000);
    srv.poll(now + 9'500'000'000);  // the keepalive is seen "at 9.5 s"
  }
  srv.poll(now + 18'000'000'000);
  CHECK(srv.clients() == 1);  // 8.5 s after the keepalive
  srv.poll(now + 20'000'000'000);
  CHECK(srv.clients() == 0);
}

TEST_CASE("natnet server: changed definitions flag frames until MODELDEF is asked again",
          "[natnet][server]") {
  skein::mocap::SourceOptions cfg;
  cfg.server_ip = "127.0.0.61";
  cfg.command_port = 30630;
  cfg.data_port = 30631;
  sim::NatNetServer srv(cfg, {3, 0}, {{"uav1", 12}, {"uav2", 13}});
  RawClient c(30630);
  c.send(nn::encode_connect({"NatNetLib", {3, 0, 0, 0}, {3, 0, 0, 0}}));
  REQUIRE_FALSE(c.recv(srv).empty());
  auto frame_params = [&] {
    sim::FrameIn f;
    f.bodies = {{12, {1, 2, 3}, skein::core::Quat::Identity(), 0.0f, true}};
    srv.send_frame(f);
    const auto r = c.recv(srv);
    auto d = std::make_unique<nn::Frame>();
    REQUIRE_FALSE(nn::decode_frame(r, {3, 0}, *d));
    return d->frame_params;
  };
  CHECK((frame_params() & nn::kFrameModelsChanged) == 0);
  srv.set_models({{"uav1", 12}, {"uav2", 13}});  // the same list: no change
  CHECK((frame_params() & nn::kFrameModelsChanged) == 0);
  srv.set_models({{"uav1", 12}, {"spare", 13}});
  CHECK((frame_params() & nn::kFrameModelsChanged) != 0);
  CHECK((frame_params() & nn::kFrameModelsChanged) != 0);  // every frame until asked
  c.send({4, 0, 0, 0});
  nn::ModelDef md;
  REQUIRE_FALSE(nn::decode_model_def(c.recv(srv), {3, 0}, md));
  REQUIRE(md.rigid_bodies.size() == 2);
  CHECK(md.rigid_bodies[1].name == "spare");
  CHECK((frame_params() & nn::kFrameModelsChanged) == 0);
}

TEST_CASE("natnet server: streaming ids are configured, shuffled or the body ids, never clashing",
          "[natnet][server]") {
  std::vector<skein::config::DroneConfig> ds(4);
  for (std::size_t i = 0; i < ds.size(); ++i) ds[i].name = "uav" + std::to_string(i + 1);
  CHECK(sim::streaming_ids(ds, {}, false, 1) == std::vector<int>{1, 2, 3, 4});
  ds[1].body_id = 7;
  CHECK(sim::streaming_ids(ds, {}, false, 1) == std::vector<int>{1, 7, 3, 4});
  CHECK(sim::streaming_ids(ds, {11, 12, 13, 14}, false, 1) == std::vector<int>{11, 12, 13, 14});
  for (std::uint32_t seed : {1u, 2u, 3u}) {
    const auto ids = sim::streaming_ids(ds, {}, true, seed);
    REQUIRE(ids.size() == 4);
    for (std::size_t i = 0; i < 4; ++i) CHECK(ids[i] != static_cast<int>(i) + 1);  // none in place
    CHECK(std::is_permutation(ids.begin(), ids.end(), std::vector<int>{1, 2, 3, 4}.begin()));
  }
  CHECK_THROWS_WITH(sim::streaming_ids(ds, {11, 12}, false, 1),
                    Catch::Contains("2 ids for 4 drones"));
  ds[3].body_id = 3;
  CHECK_THROWS_WITH(sim::streaming_ids(ds, {}, false, 1),
                    Catch::Contains("two drones on streaming id 3 (uav3, uav4)"));
}

TEST_CASE("natnet server: natnet_rename and natnet_ids fault lines parse or say what is wrong",
          "[natnet][server]") {
  std::string err;
  auto e = sim::parse_fault("natnet_rename uav2 spare", err);
  REQUIRE(e);
  CHECK(e->kind == sim::FaultKind::natnet_rename);
  CHECK(e->drone == "uav2");
  CHECK(e->text == "spare");
  e = sim::parse_fault("natnet_ids uav3 21", err);
  REQUIRE(e);
  CHECK(e->kind == sim::FaultKind::natnet_id);
  CHECK(e->value == 21);
  CHECK_FALSE(sim::parse_fault("natnet_ids uav3 -1", err));
  CHECK(err.find("whole number >= 0") != std::string::npos);
  CHECK_FALSE(sim::parse_fault("natnet_ids uav3 x", err));
  CHECK(err.find("'x' is not a number") != std::string::npos);
  CHECK_FALSE(sim::parse_fault("natnet_rename uav2", err));
  CHECK(err.find("<drone> <new_name>") != std::string::npos);
}

namespace {
// 1000 bodies, each its own values (the fleet cap is core::kMaxDrones = 1024).
sim::FrameIn thousand_bodies() {
  sim::FrameIn f;
  f.frame = 77;
  for (int i = 0; i < 1000; ++i) {
    sim::NatNetFrameBody b;
    b.id = 1 + i;
    b.position = {0.01 * i, -0.02 * i, 0.5 + 0.001 * i};
    b.orientation = skein::core::Quat(std::cos(0.001 * i), 0, 0, std::sin(0.001 * i));
    b.mean_error = 1e-4f * static_cast<float>(i % 10);
    b.valid = i % 7 != 3;
    f.bodies.push_back(b);
  }
  return f;
}
}  // namespace

TEST_CASE("natnet server: a 1000-body frame is one datagram and decodes body for body",
          "[natnet][server][fleet]") {
  const sim::FrameIn f = thousand_bodies();
  for (const nn::Version v : kVersions) {
    INFO("version " << v.major << "." << v.minor);
    const auto p = sim::encode_frame(v, f);
    // header 4, frame number 4, 7 counts (8 with 4.1's assets, each then with a byte count),
    // 38 bytes per body, suffix 40 (48 in 4.1), frameParams 2, endOfData 4.
    const std::size_t expect = v.has_byte_counts() ? 4 + 4 + 8 * 8 + 38000 + 48 + 2 + 4
                                                   : 4 + 4 + 7 * 4 + 38000 + 40 + 2 + 4;
    CHECK(p.size() == expect);
    CHECK(p.size() <= nn::kMaxPacket);
    auto d = std::make_unique<nn::Frame>();
    const nn::Error e = nn::decode_frame(p, v, *d);
    INFO(e.message());
    REQUIRE_FALSE(e);
    CHECK(d->frame_number == 77);
    CHECK(d->n_bodies_total == 1000);
    REQUIRE(d->n_bodies == 1000);
    for (std::size_t i = 0; i < 1000; ++i) {
      const nn::RigidBody& b = d->bodies[i];
      const sim::NatNetFrameBody& in = f.bodies[i];
      INFO("body " << i);
      CHECK(b.id == in.id);
      CHECK(b.x == static_cast<float>(in.position.x()));
      CHECK(b.y == static_cast<float>(in.position.y()));
      CHECK(b.z == static_cast<float>(in.position.z()));
      CHECK(b.qx == static_cast<float>(in.orientation.x()));
      CHECK(b.qz == static_cast<float>(in.orientation.z()));
      CHECK(b.qw == static_cast<float>(in.orientation.w()));
      CHECK(b.mean_error == in.mean_error);
      CHECK(b.tracking_valid() == in.valid);
    }
    // The model definitions of 1000 bodies fit one datagram too and name every body.
    std::vector<sim::NatNetModel> models;
    for (int i = 1; i <= 1000; ++i) models.push_back({"uav" + std::to_string(i), i});
    const auto md_p = sim::encode_model_def(v, models);
    CHECK(md_p.size() <= nn::kMaxPacket);
    nn::ModelDef md;
    REQUIRE_FALSE(nn::decode_model_def(md_p, v, md));
    REQUIRE(md.rigid_bodies.size() == 1000);
    CHECK(md.rigid_bodies[999].name == "uav1000");
    CHECK(md.rigid_bodies[999].id == 1000);
  }
}

TEST_CASE("natnet server: a truncated 1000-body frame is refused, never read past its end",
          "[natnet][server][fleet]") {
  const nn::Version v{3, 0};
  const auto whole = sim::encode_frame(v, thousand_bodies());
  auto d = std::make_unique<nn::Frame>();
  for (std::size_t cut :
       {std::size_t{100}, whole.size() / 2, whole.size() - 60, whole.size() - 1}) {
    INFO("cut to " << cut << " of " << whole.size() << " bytes");
    std::vector<std::uint8_t> p(whole.begin(), whole.begin() + static_cast<std::ptrdiff_t>(cut));
    // As received (a short read): nDataBytes says more than came.
    nn::Error e = nn::decode_frame(p, v, *d);
    REQUIRE(e);
    CHECK(e.message().find("offset") != std::string::npos);
    // A sender that cut the frame and fixed nDataBytes: the counts no longer fit.
    const auto n = static_cast<std::uint16_t>(cut - 4);
    std::memcpy(p.data() + 2, &n, 2);
    e = nn::decode_frame(p, v, *d);
    REQUIRE(e);
    INFO(e.message());
    CHECK(e.offset <= p.size());
    if (cut < whole.size() - 60) CHECK(std::string(e.field).find("rigid bod") != std::string::npos);
  }
}

TEST_CASE("natnet server: a frame over one datagram cannot be encoded, and says so",
          "[natnet][server][fleet]") {
  sim::FrameIn f;
  f.bodies.resize(1800);  // 1800 x 38 B > 65503
  try {
    (void)sim::encode_frame({3, 0}, f);
    FAIL("encoded a frame over one datagram");
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    CHECK(m.find("1800 rigid bodies") != std::string::npos);
    CHECK(m.find("max 65503") != std::string::npos);
  }
  f.bodies.resize(1700);  // 64.7 kB: fits
  CHECK(sim::encode_frame({3, 0}, f).size() <= nn::kMaxPacket);
}
