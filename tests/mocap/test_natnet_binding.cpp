// NatNet CONNECT as NatNetLib sends it, and bodies bound by name through the model definitions.
// In-process server (the sim's NatNetServer) and client on 127.0.0.62 / 127.0.0.63, ports
// 30710..30751 (unique to this file, so ctest -j runs it beside the other mocap tests). Waits
// are bounded loops that end as soon as the awaited event happened (failure guards, not timing
// assertions).
#include <arpa/inet.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <mutex>
#include <string>
#include <vector>

#include "natnet_pump.hpp"
#include "skein/config/to_parts.hpp"
#include "skein/mocap/natnet.hpp"
#include "skein/mocap/natnet_client.hpp"
#include "skein/mocap/source.hpp"
#include "skein/sim/natnet_server.hpp"

namespace nn = skein::mocap::natnet;
namespace sim = skein::sim;
namespace core = skein::core;
using skein::mocap::BodyBinding;
using skein::mocap::PoseBuffer;

namespace {

skein::mocap::SourceOptions lab(const char* ip, int command_port) {
  skein::mocap::SourceOptions cfg;
  cfg.server_ip = ip;
  cfg.local_ip = ip;
  cfg.command_port = command_port;
  cfg.data_port = command_port + 1;
  cfg.up_axis = core::UpAxis::Z;
  return cfg;
}

std::vector<skein::config::DroneConfig> drones(std::initializer_list<const char*> names) {
  std::vector<skein::config::DroneConfig> out;
  for (const char* n : names) {
    skein::config::DroneConfig d;
    d.name = n;
    d.body_name = n;  // what the config loader gives a drone with neither body_id nor body_name
    out.push_back(d);
  }
  return out;
}

// Every frame: body id k sits at x = k metres (so a pose names the body it came from).
sim::FrameIn frame_of(const std::vector<int>& ids, int n, std::int16_t params = 0) {
  sim::FrameIn f;
  f.frame = 100 + n;
  for (int id : ids) {
    sim::NatNetFrameBody b;
    b.id = id;
    b.position = {static_cast<double>(id), 0.5, 1.0};
    f.bodies.push_back(b);
  }
  f.frame_params = params;
  return f;
}

using skein::sim::test::pump;

const std::string kCaptures = std::string(SKEIN_SHARED_DIR) + "/natnet-captures/";

}  // namespace

TEST_CASE("natnet connect: the encoder equals NatNetLib's real CONNECT byte for byte",
          "[natnet][connect]") {
  // Hand-built from the layout: header (0, 264), name[256] zero-padded, app[4], natnet[4].
  const auto pkt = nn::encode_connect({"NatNetLib", {3, 0, 0, 0}, {3, 0, 0, 0}});
  REQUIRE(pkt.size() == 268);
  CHECK(pkt[0] == 0);
  CHECK(pkt[1] == 0);
  CHECK(pkt[2] == 8);  // 264 = 0x0108, little-endian
  CHECK(pkt[3] == 1);
  CHECK(std::memcmp(pkt.data() + 4, "NatNetLib", 9) == 0);
  for (std::size_t i = 4 + 9; i < 4 + 256; ++i) CHECK(pkt[i] == 0);
  CHECK(pkt[260] == 3);
  CHECK(pkt[264] == 3);

  nn::SenderInfo back;
  REQUIRE_FALSE(nn::decode_connect(pkt, back));
  CHECK(back.name == "NatNetLib");
  // A bare "Ping" is refused, as strict servers refuse it.
  const std::vector<std::uint8_t> ping{0, 0, 5, 0, 'P', 'i', 'n', 'g', 0};
  const nn::Error e = nn::decode_connect(ping, back);
  CHECK(e.code == nn::Errc::short_packet);
  CHECK(e.message().find("264") != std::string::npos);

  if (!std::filesystem::exists(kCaptures + "connect_packet_v3.bin")) {
    WARN("SKIPPED: " << kCaptures << " is absent; the real CONNECT capture is not compared");
    return;
  }
  std::ifstream f(kCaptures + "connect_packet_v3.bin", std::ios::binary);
  const std::vector<std::uint8_t> real{std::istreambuf_iterator<char>(f),
                                       std::istreambuf_iterator<char>()};
  CHECK(real == pkt);
  REQUIRE_FALSE(nn::decode_connect(real, back));
  CHECK(back.natnet_version == std::array<std::uint8_t, 4>{3, 0, 0, 0});
}

TEST_CASE("natnet client: the CONNECT on the wire is the full 268-byte sender record",
          "[natnet][connect]") {
  // A test socket posing as the server receives what skeind's client sends.
  const auto cfg = lab("127.0.0.62", 30710);
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(30710);
  inet_pton(AF_INET, "127.0.0.62", &a.sin_addr);
  REQUIRE(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0);
  PoseBuffer buf(1);
  auto src = skein::mocap::make_natnet_source(cfg, {{"uav1", -1, 0}}, buf);
  src->start();
  std::vector<std::uint8_t> got(70000);
  ssize_t n = -1;
  pollfd p{fd, POLLIN, 0};
  if (::poll(&p, 1, 3000) == 1) n = ::recv(fd, got.data(), got.size(), 0);
  src->stop();
  ::close(fd);
  REQUIRE(n == 268);
  got.resize(static_cast<std::size_t>(n));
  nn::Header h;
  REQUIRE_FALSE(nn::read_header(got, h));
  CHECK(h.id == nn::kConnect);
  CHECK(h.n_bytes == 264);
  const std::size_t name_len = std::strlen(reinterpret_cast<const char*>(got.data() + 4));
  CHECK(name_len > 0);
  CHECK(name_len < 256);
  for (std::size_t i = 4 + name_len; i < 4 + 256; ++i) CHECK(got[i] == 0);  // zero-padded
  CHECK(got[264] == 4);  // natnetVersion 4.1.0.0, as NatNet SDK 4.1's own client claims
  CHECK(got[265] == 1);
}

TEST_CASE("natnet client: streaming ids unlike list positions bind by name", "[natnet][binding]") {
  const auto cfg = lab("127.0.0.62", 30720);
  // Motive's ids are its own: uav1 is 12, uav2 is 13, uav3 is 11 (never 1, 2, 3).
  sim::NatNetServer srv(cfg, {4, 1}, {{"uav1", 12}, {"uav2", 13}, {"uav3", 11}});
  const auto ds = drones({"uav1", "uav2", "uav3"});
  PoseBuffer buf(3);
  auto src = skein::mocap::make_natnet_source(
      cfg, skein::config::bindings_for(ds, skein::config::MocapProtocol::natnet), buf);
  CHECK(buf.read_binding(0).state == core::BindState::waiting);
  src->start();
  const bool ok = pump(
      srv,
      [](int n) {
        return frame_of({11, 12, 13}, n);
      },
      [&] { return buf.version(0) > 0 && buf.version(1) > 0 && buf.version(2) > 0; });
  src->stop();
  REQUIRE(ok);
  // Each slot has its own body's pose (x = the streaming id of the body named like the drone).
  CHECK(buf.read(0).x == Approx(12.0));
  CHECK(buf.read(1).x == Approx(13.0));
  CHECK(buf.read(2).x == Approx(11.0));
  for (std::size_t i = 0; i < 3; ++i)
    CHECK(buf.read_binding(i).state == core::BindState::bound_by_name);
  CHECK(buf.read_binding(2).id == 11);
  const auto st = src->stats();
  REQUIRE(st.bodies.size() == 3);
  CHECK(st.bodies[1].binding == "bound by name");
  CHECK(st.bodies[1].binding_detail.empty());

  // body_id alone binds by id.
  PoseBuffer buf2(1);
  auto by_id = skein::mocap::make_natnet_source(cfg, {{"", 13, 0}}, buf2);
  by_id->start();
  const bool ok2 = pump(
      srv,
      [](int n) {
        return frame_of({11, 12, 13}, n);
      },
      [&] { return buf2.version(0) > 0; });
  by_id->stop();
  REQUIRE(ok2);
  CHECK(buf2.read(0).x == Approx(13.0));
  CHECK(buf2.read_binding(0).state == core::BindState::bound_by_id);
}

TEST_CASE("natnet client: a name not in the definitions and an id that disagrees are reported",
          "[natnet][binding]") {
  const auto cfg = lab("127.0.0.63", 30730);
  sim::NatNetServer srv(cfg, {3, 0}, {{"uav1", 12}, {"uav2", 13}, {"uav3", 11}});
  PoseBuffer buf(3);
  // uav1 by name; "ghost" is in no definition; uav2 says body_id 11, which is uav3's.
  auto src = skein::mocap::make_natnet_source(
      cfg, {{"uav1", -1, 0}, {"ghost", -1, 1}, {"uav2", 11, 2}}, buf);
  std::mutex mu;
  std::vector<std::string> lines;
  src->set_on_binding([&](const std::string& l) {
    std::lock_guard<std::mutex> lk(mu);
    lines.push_back(l);
  });
  src->start();
  const bool ok = pump(
      srv,
      [](int n) {
        return frame_of({11, 12, 13}, n);
      },
      [&] {
        return buf.version(0) > 3 && buf.read_binding(1).state != core::BindState::waiting &&
               buf.read_binding(2).state != core::BindState::waiting;
      });
  src->stop();
  REQUIRE(ok);
  CHECK(buf.read(0).x == Approx(12.0));
  CHECK(buf.read_binding(1).state == core::BindState::name_missing);
  CHECK(buf.version(1) == 0);  // no pose: never another drone's
  const core::BindingState dis = buf.read_binding(2);
  CHECK(dis.state == core::BindState::disagree);
  CHECK(std::string(dis.defined_name.data()) == "uav3");
  CHECK(buf.version(2) == 0);  // neither body 11 (uav3) nor body 13 (uav2) is taken on trust
  const auto st = src->stats();
  CHECK(st.bodies[1].binding == "name not in definitions");
  CHECK(st.bodies[1].binding_detail ==
        "mocap body 'ghost' is not in the server's model definitions");
  CHECK(st.bodies[2].binding_detail == "mocap body_id 11 is 'uav3' in the definitions, not 'uav2'");
  std::lock_guard<std::mutex> lk(mu);
  bool logged = false;
  for (const auto& l : lines) logged = logged || l.find("'ghost' is not in") != std::string::npos;
  CHECK(logged);
}

TEST_CASE("natnet client: definitions that change mid-session are re-requested and rebound",
          "[natnet][binding]") {
  const auto cfg = lab("127.0.0.63", 30740);
  sim::NatNetServer srv(cfg, {4, 1}, {{"uav1", 12}, {"uav2", 13}, {"uav3", 11}});
  const auto ds = drones({"uav1", "uav2", "uav3"});
  PoseBuffer buf(3);
  auto src = skein::mocap::make_natnet_source(
      cfg, skein::config::bindings_for(ds, skein::config::MocapProtocol::natnet), buf);
  src->start();
  std::vector<int> ids{11, 12, 13};
  auto frames = [&](int n) { return frame_of(ids, n); };
  REQUIRE(pump(srv, frames, [&] { return buf.version(1) > 0 && buf.version(2) > 0; }));

  // Motive renames uav2 away; the ids stay, so only the frames' models-changed bit (sent
  // until a client asks for MODELDEF again) can tell the client to re-request.
  srv.set_models({{"uav1", 12}, {"spare", 13}, {"uav3", 11}});
  REQUIRE(pump(srv, frames,
               [&] { return buf.read_binding(1).state == core::BindState::name_missing; }));
  const std::uint64_t v1 = buf.version(1);
  // Then uav3 gets a new streaming id: rebound to it, its pose follows.
  srv.set_models({{"uav1", 12}, {"spare", 13}, {"uav3", 21}});
  ids = {21, 12, 13};
  const bool ok =
      pump(srv, frames, [&] { return buf.read_binding(2).id == 21 && buf.read(2).x > 20.0; });
  REQUIRE(pump(srv, frames, [&] { return buf.version(0) > buf.version(1) + 20; }));
  src->stop();
  REQUIRE(ok);
  CHECK(buf.read(2).x == Approx(21.0));  // uav3 followed its new id
  CHECK(buf.version(1) == v1);           // uav2's pose stopped: the loop's mocap-loss rules act
  CHECK(buf.read(1).x == Approx(13.0));  // its last pose was from body 13, never a new one
  CHECK(src->stats().bodies[1].binding_detail ==
        "mocap body 'uav2' is not in the server's model definitions");
}

TEST_CASE("natnet client: after a models-changed frame no name is trusted until MODELDEF",
          "[natnet][binding]") {
  const auto cfg = lab("127.0.0.63", 30746);
  sim::NatNetServer srv(cfg, {3, 0}, {{"uav1", 12}, {"uav2", 13}});
  auto ds = drones({"uav1", "uav2"});
  ds[1].body_name.clear();  // uav2 binds by a bare body_id
  ds[1].body_id = 13;
  PoseBuffer buf(2);
  auto src = skein::mocap::make_natnet_source(
      cfg, skein::config::bindings_for(ds, skein::config::MocapProtocol::natnet), buf);
  src->start();
  const std::vector<int> ids{12, 13};
  REQUIRE(pump(
      srv, [&](int n) { return frame_of(ids, n); },
      [&] { return buf.version(0) > 0 && buf.version(1) > 0; }));
  // Frames flag changed models, and the server does not read the client's REQUEST_MODELDEF
  // (no poll()): id 12 may now be another body, so uav1 (bound by name) gets no pose while
  // uav2 (bound by a bare id) keeps flowing. Frames are handled in order, so once uav2 has the
  // first flagged frame's sample, every earlier frame is done.
  auto flagged_until = [&](std::uint64_t v1) {
    for (int i = 0; i < 2500 && buf.version(1) < v1; ++i) {
      srv.send_frame(frame_of(ids, 1000 + i, nn::kFrameModelsChanged));
      ::usleep(2000);
    }
    return buf.version(1) >= v1;
  };
  REQUIRE(flagged_until(buf.version(1) + 1));
  const std::uint64_t v0 = buf.version(0);
  REQUIRE(flagged_until(buf.version(1) + 50));
  CHECK(buf.version(0) == v0);  // 50 frames of uav2, none of uav1
  // Serve MODELDEF: the names are trusted again (the bit keeps its level: only its rising edge
  // is a change).
  bool resumed = false;
  for (int i = 0; i < 2500 && !resumed; ++i) {
    srv.poll();
    srv.send_frame(frame_of(ids, 5000 + i, nn::kFrameModelsChanged));
    resumed = buf.version(0) > v0 + 10;
    ::usleep(2000);
  }
  src->stop();
  CHECK(resumed);
  CHECK(buf.read(0).x == Approx(12.0));
}

TEST_CASE("natnet client: two bindings on one streaming id are both unbound (shared_id)",
          "[natnet][binding]") {
  const auto cfg = lab("127.0.0.62", 30760);
  sim::NatNetServer srv(cfg, {4, 1}, {{"uav1", 1}, {"uav2", 2}, {"uav3", 3}});
  auto ds = drones({"uav1", "uav2", "uav3"});
  ds[0].body_name.clear();  // uav1 `body_id: 2` only; uav2 by name, which the server gives id 2
  ds[0].body_id = 2;
  PoseBuffer buf(3);
  auto src = skein::mocap::make_natnet_source(
      cfg, skein::config::bindings_for(ds, skein::config::MocapProtocol::natnet), buf);
  src->start();
  const std::vector<int> ids{1, 2, 3};
  // uav3 has poses: the definitions were read, frames flow. Then 50 more frames of uav3.
  REQUIRE(pump(
      srv, [&](int n) { return frame_of(ids, n); }, [&] { return buf.version(2) > 0; }));
  const std::uint64_t v2 = buf.version(2);
  REQUIRE(pump(
      srv, [&](int n) { return frame_of(ids, 100 + n); },
      [&] { return buf.version(2) >= v2 + 50; }));
  src->stop();
  CHECK(buf.version(0) == 0);  // neither drone on id 2 ever got a pose
  CHECK(buf.version(1) == 0);
  CHECK(buf.read_binding(0).state == core::BindState::shared_id);
  CHECK(buf.read_binding(1).state == core::BindState::shared_id);
  CHECK(buf.read_binding(2).state == core::BindState::bound_by_name);
  const auto st = src->stats();
  REQUIRE(st.bodies.size() == 3);
  CHECK(st.bodies[0].binding == "streaming id shared");
  CHECK(st.bodies[0].binding_detail ==
        "mocap body_id 2 is also named by another drone's body 'uav2' (one body, two drones)");
  CHECK(st.bodies[1].binding_detail ==
        "mocap body 'uav2' has streaming id 2, which another drone's body_id also names (one "
        "body, two drones)");
  CHECK(st.bodies[2].binding_detail.empty());
}

TEST_CASE("natnet client: two definitions with one id unbind both bodies named by them",
          "[natnet][binding]") {
  const auto cfg = lab("127.0.0.62", 30762);
  // As the sim's natnet_ids fault does: uav1 and uav2 are both defined as streaming id 5.
  sim::NatNetServer srv(cfg, {3, 1}, {{"uav1", 5}, {"uav2", 5}, {"uav3", 7}});
  const auto ds = drones({"uav1", "uav2", "uav3"});
  PoseBuffer buf(3);
  auto src = skein::mocap::make_natnet_source(
      cfg, skein::config::bindings_for(ds, skein::config::MocapProtocol::natnet), buf);
  src->start();
  const std::vector<int> ids{5, 7};
  REQUIRE(pump(
      srv, [&](int n) { return frame_of(ids, n); }, [&] { return buf.version(2) > 0; }));
  const std::uint64_t v2 = buf.version(2);
  REQUIRE(pump(
      srv, [&](int n) { return frame_of(ids, 100 + n); },
      [&] { return buf.version(2) >= v2 + 50; }));
  src->stop();
  CHECK(buf.version(0) == 0);
  CHECK(buf.version(1) == 0);
  CHECK(buf.read_binding(0).state == core::BindState::shared_id);
  CHECK(buf.read_binding(1).state == core::BindState::shared_id);
  CHECK(buf.read_binding(2).bound());
  CHECK(src->stats().bodies[1].binding_detail ==
        "mocap body 'uav2' has streaming id 5, which another drone's body 'uav1' also names (one "
        "body, two drones)");
}

TEST_CASE("natnet client: a default or out-of-range binding reads as waiting, not bound",
          "[natnet][binding]") {
  PoseBuffer buf(1);
  CHECK(buf.read_binding(0).state == core::BindState::waiting);
  CHECK_FALSE(buf.read_binding(0).bound());
  CHECK_FALSE(buf.read_binding(7).bound());
  CHECK_FALSE(core::BindingState{}.bound());
}
