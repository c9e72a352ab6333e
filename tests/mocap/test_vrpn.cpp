// VRPN: the decoder pinned by byte vectors written by hand from the protocol facts
// (../shared/reference/mocap-protocols.md), the sim's encoder pinned the same way, and the
// client against the sim's server over loopback (127.0.0.61-63, one per test case, port 30883: used
// by no other test).
#include <catch2/catch.hpp>

#include <chrono>
#include <cmath>
#include <thread>
#include <vector>

#include "skein/mocap/vrpn.hpp"
#include "skein/mocap/vrpn_client.hpp"
#include "skein/sim/vrpn_server.hpp"

using namespace skein;
namespace vrpn = skein::mocap::vrpn;
using Bytes = std::vector<std::uint8_t>;

namespace {
// Pos_Quat from tracker sender 2, type 0, seq 7, t = 1 s + 500000 us, pos (1, -2.5, 0.5), q =
// identity.
const Bytes kPosQuat = {
    0x00, 0x00, 0x00, 0x58,                          // length = 24 + 64
    0x00, 0x00, 0x00, 0x01,                          // sec
    0x00, 0x07, 0xA1, 0x20,                          // usec = 500000
    0x00, 0x00, 0x00, 0x02,                          // sender
    0x00, 0x00, 0x00, 0x00,                          // type
    0x00, 0x00, 0x00, 0x07,                          // sequence
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,  // sensor 0, padding
    0x3F, 0xF0, 0,    0,    0,    0,    0,    0,     // x = 1.0
    0xC0, 0x04, 0,    0,    0,    0,    0,    0,     // y = -2.5
    0x3F, 0xE0, 0,    0,    0,    0,    0,    0,     // z = 0.5
    0,    0,    0,    0,    0,    0,    0,    0,     // qx
    0,    0,    0,    0,    0,    0,    0,    0,     // qy
    0,    0,    0,    0,    0,    0,    0,    0,     // qz
    0x3F, 0xF0, 0,    0,    0,    0,    0,    0,     // qw = 1.0
};
// SENDER_DESCRIPTION (type -1) of sender id 3 named "uav1": body int32 5, "uav1\0", pad to 16.
const Bytes kSenderDesc = {
    0x00, 0x00, 0x00, 0x21,                          // length = 24 + 9
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,  // sec, usec
    0x00, 0x00, 0x00, 0x03,                          // sender = the id described
    0xFF, 0xFF, 0xFF, 0xFF,                          // type = -1
    0x00, 0x00, 0x00, 0x00,                          // sequence
    0x00, 0x00, 0x00, 0x05, 'u',  'a',  'v',  '1',  0x00, 0, 0, 0, 0, 0, 0, 0,
};
}  // namespace

TEST_CASE("vrpn cookie: ours is the documented text, peers checked by major version") {
  const auto c = vrpn::make_cookie();
  REQUIRE(c.size() == 24);
  CHECK(std::string(reinterpret_cast<const char*>(c.data())) == "vrpn: ver. 07.35  0");
  CHECK(vrpn::check_cookie(c).empty());
  Bytes other(24, 0);
  const std::string v38 = "vrpn: ver. 07.38  0";
  std::copy(v38.begin(), v38.end(), other.begin());
  CHECK(vrpn::check_cookie(other).empty());
  const std::string v06 = "vrpn: ver. 06.01  0";
  std::copy(v06.begin(), v06.end(), other.begin());
  CHECK_THAT(vrpn::check_cookie(other), Catch::Contains("06"));
  CHECK_THAT(vrpn::check_cookie(Bytes(24, 'x')), Catch::Contains("not a VRPN cookie"));
  CHECK_THAT(vrpn::check_cookie(Bytes(10, 0)), Catch::Contains("too short"));
}

TEST_CASE("vrpn decoder: hand-written Pos_Quat message") {
  vrpn::Message m;
  std::string_view err;
  REQUIRE(vrpn::parse_message(kPosQuat, m, err) == vrpn::Parse::ok);
  CHECK(m.consumed == 88);
  CHECK(m.header.length == 88);
  CHECK(m.header.sec == 1);
  CHECK(m.header.usec == 500000);
  CHECK(m.header.sender == 2);
  CHECK(m.header.type == 0);
  CHECK(m.header.sequence == 7);
  vrpn::PosQuat pq;
  REQUIRE(vrpn::parse_pos_quat(m.body, pq, err));
  CHECK(pq.sensor == 0);
  CHECK(pq.pos[0] == 1.0);
  CHECK(pq.pos[1] == -2.5);
  CHECK(pq.pos[2] == 0.5);
  CHECK(pq.quat[3] == 1.0);
}

TEST_CASE("vrpn decoder: hand-written sender description, padded to 8") {
  vrpn::Message m;
  std::string_view err, name;
  REQUIRE(vrpn::parse_message(kSenderDesc, m, err) == vrpn::Parse::ok);
  CHECK(m.consumed == 40);  // 24 + padded(9)
  CHECK(m.header.type == vrpn::kSenderDescription);
  CHECK(m.header.sender == 3);
  REQUIRE(vrpn::parse_description(m.body, name, err));
  CHECK(name == "uav1");
}

TEST_CASE("vrpn decoder: a stream of messages arriving in pieces") {
  Bytes stream = kSenderDesc;
  stream.insert(stream.end(), kPosQuat.begin(), kPosQuat.end());
  for (std::size_t cut = 0; cut < stream.size(); ++cut) {
    vrpn::Message m;
    std::string_view err;
    const auto st = vrpn::parse_message({stream.data(), cut}, m, err);
    if (cut < 40) {
      CHECK(st == vrpn::Parse::need_more);
    } else {
      REQUIRE(st == vrpn::Parse::ok);
      CHECK(m.consumed == 40);
      const auto st2 = vrpn::parse_message({stream.data() + 40, cut - 40}, m, err);
      CHECK(st2 == vrpn::Parse::need_more);  // the 88-byte message is never complete before the end
    }
  }
}

TEST_CASE("vrpn decoder: hostile input is refused with a reason") {
  vrpn::Message m;
  std::string_view err;
  Bytes bad = kPosQuat;
  bad[3] = 0x10;  // length 16 < header
  CHECK(vrpn::parse_message(bad, m, err) == vrpn::Parse::error);
  CHECK(err == "message length shorter than its header");
  bad = kPosQuat;
  bad[0] = 0x7F;  // 2 GB body
  CHECK(vrpn::parse_message(bad, m, err) == vrpn::Parse::error);
  bad = kPosQuat;
  bad[0] = 0xFF;  // negative length
  CHECK(vrpn::parse_message(bad, m, err) == vrpn::Parse::error);

  vrpn::PosQuat pq;
  CHECK_FALSE(vrpn::parse_pos_quat(std::span(kPosQuat).subspan(24, 63), pq, err));
  Bytes nan_body(kPosQuat.begin() + 24, kPosQuat.end());
  nan_body[8] = 0x7F;  // x = NaN
  nan_body[9] = 0xF8;
  CHECK_FALSE(vrpn::parse_pos_quat(nan_body, pq, err));
  CHECK(err == "Pos_Quat position not finite");
  Bytes zero_q(kPosQuat.begin() + 24, kPosQuat.end());
  zero_q[56] = 0;
  zero_q[57] = 0;
  CHECK_FALSE(vrpn::parse_pos_quat(zero_q, pq, err));

  std::string_view name;
  const Bytes desc_len_over = {0x00, 0x00, 0x01, 0x00, 'a'};
  CHECK_FALSE(vrpn::parse_description(desc_len_over, name, err));
  const Bytes desc_neg = {0xFF, 0xFF, 0xFF, 0xFF};
  CHECK_FALSE(vrpn::parse_description(desc_neg, name, err));
  CHECK_FALSE(vrpn::parse_description(Bytes{0, 0}, name, err));
}

TEST_CASE("vrpn encoder (sim): bytes equal the hand-written vectors") {
  CHECK(sim::VrpnServer::encode_pos_quat(2, 0, core::Vec3(1.0, -2.5, 0.5), core::Quat::Identity(),
                                         1, 500000, 7) == kPosQuat);
  CHECK(sim::VrpnServer::encode_description(vrpn::kSenderDescription, 3, "uav1", 0, 0, 0) ==
        kSenderDesc);
}

namespace {
// ctest runs the test cases at the same time, so each one that serves gets its own address.
mocap::SourceOptions test_cfg(const std::string& server_ip) {
  mocap::SourceOptions c;
  c.protocol = mocap::Protocol::vrpn;
  c.server_ip = server_ip;
  c.vrpn_port = 30883;
  c.local_ip = "127.0.0.1";
  return c;
}

// Runs the server's poll/send loop until `done` or ~5 s; returns whether `done` became true.
template <class Done>
bool pump(sim::VrpnServer& srv, const std::vector<sim::VrpnServer::Body>& bodies, Done done) {
  for (int i = 0; i < 500; ++i) {
    srv.poll();
    srv.send_frame(bodies, std::chrono::duration_cast<std::chrono::nanoseconds>(
                               std::chrono::system_clock::now().time_since_epoch())
                               .count());
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}
}  // namespace

TEST_CASE("vrpn client against the sim server: poses land in their slots, Y-up converted") {
  sim::VrpnServer srv("127.0.0.61", 30883, {"uav1", "other", "uav2"});
  mocap::PoseBuffer buf(3);
  auto cfg = test_cfg("127.0.0.61");
  cfg.up_axis = core::UpAxis::Y;
  // uav3 is a tracker the server never names.
  auto src = mocap::make_vrpn_source(cfg, {{"uav1", -1, 0}, {"uav2", -1, 1}, {"uav3", -1, 2}}, buf);
  CHECK(buf.read_binding(0).state == core::BindState::waiting);  // not bound before the server
  src->start();
  // Y-up world: (x, y_up, z) = (0.3, 1.2, -0.4)  ->  Z-up (0.3, 0.4, 1.2).
  const std::vector<sim::VrpnServer::Body> bodies = {
      {0, core::Vec3(0.3, 1.2, -0.4), core::Quat::Identity()},
      {1, core::Vec3(9, 9, 9), core::Quat::Identity()},
      {2, core::Vec3(-1.0, 0.8, 2.0), core::Quat::Identity()},
  };
  REQUIRE(pump(srv, bodies, [&] { return buf.read(0).valid && buf.read(1).valid; }));
  const auto a = buf.read(0);
  CHECK(a.x == Approx(0.3));
  CHECK(a.y == Approx(0.4));
  CHECK(a.z == Approx(1.2));
  CHECK(a.receive_ns >= a.capture_ns);
  const auto b = buf.read(1);
  CHECK(b.x == Approx(-1.0));
  CHECK(b.y == Approx(-2.0));
  CHECK(b.z == Approx(0.8));
  const auto st = src->stats();
  CHECK(st.connected);
  CHECK(st.unknown_body > 0);  // "other" has no binding
  REQUIRE(st.bodies.size() == 3);
  CHECK(st.bodies[0].samples > 0);
  // Named by the server's sender descriptions: bound; never named: waiting, with the reason.
  CHECK(buf.read_binding(0).state == core::BindState::bound_by_name);
  CHECK(buf.read_binding(1).state == core::BindState::bound_by_name);
  CHECK(buf.read_binding(2).state == core::BindState::waiting);
  CHECK(st.bodies[0].binding == "bound by name");
  CHECK(st.bodies[2].binding_detail == "waiting for the server to name tracker 'uav3'");
  CHECK_FALSE(buf.read(2).valid);
  src->stop();
}

TEST_CASE("vrpn client reconnects when the server restarts") {
  mocap::PoseBuffer buf(1);
  auto src = mocap::make_vrpn_source(test_cfg("127.0.0.62"), {{"uav1", -1, 0}}, buf);
  src->start();
  {
    sim::VrpnServer srv("127.0.0.62", 30883, {"uav1"});
    REQUIRE(pump(srv, {{0, core::Vec3(1, 2, 3), core::Quat::Identity()}},
                 [&] { return buf.read(0).valid; }));
  }  // server gone
  sim::VrpnServer srv2("127.0.0.62", 30883, {"uav1"});
  REQUIRE(pump(srv2, {{0, core::Vec3(4, 5, 6), core::Quat::Identity()}},
               [&] { return buf.read(0).x == 4.0; }));
  CHECK(buf.read(0).z == 6.0);
  CHECK(src->stats().reconnects >= 1);
  src->stop();
}

TEST_CASE("vrpn client against the sim server: 1000 trackers, each pose in its own slot",
          "[fleet]") {
  // 1000 sender descriptions at connect, then 1000 Pos_Quat messages (88 B each) per frame in one
  // TCP send: ~88 kB a frame, read through the client's growing stream buffer.
  constexpr std::size_t kN = 1000;
  std::vector<std::string> names;
  std::vector<mocap::BodyBinding> bindings;
  std::vector<sim::VrpnServer::Body> bodies;
  for (std::size_t i = 0; i < kN; ++i) {
    names.push_back("uav" + std::to_string(i + 1));
    bindings.push_back({names.back(), -1, i});
    const double d = static_cast<double>(i);
    bodies.push_back({i, core::Vec3(0.01 * d, -0.02 * d, 1.0 + 0.001 * d), core::Quat::Identity()});
  }
  sim::VrpnServer srv("127.0.0.63", 30883, names);
  mocap::PoseBuffer buf(kN);
  auto src = mocap::make_vrpn_source(test_cfg("127.0.0.63"), bindings, buf);
  src->start();
  const auto all_valid = [&] {
    for (std::size_t i = 0; i < kN; ++i)
      if (!buf.read(i).valid) return false;
    return true;
  };
  REQUIRE(pump(srv, bodies, all_valid));
  for (std::size_t i = 0; i < kN; ++i) {
    INFO("tracker " << names[i]);
    const auto s = buf.read(i);
    CHECK(s.x == Approx(bodies[i].position.x()));
    CHECK(s.y == Approx(bodies[i].position.y()));
    CHECK(s.z == Approx(bodies[i].position.z()));
    CHECK(buf.read_binding(i).state == core::BindState::bound_by_name);
  }
  // Liveness costs one ping a second for the connection, not one per tracker (1000 a second):
  // by the second pong the client has sent two pings, one or two more if the next seconds began
  // meanwhile (a loaded machine: sanitizers, qemu). The old client had sent 2000.
  REQUIRE(pump(srv, bodies, [&] { return src->stats().pongs >= 2; }));
  const auto st = src->stats();
  CHECK(st.connected);
  CHECK(st.malformed == 0);
  CHECK(st.unknown_body == 0);
  CHECK(st.pings >= 2);
  CHECK(st.pings <= st.pongs + 2);
  CHECK(srv.counters().pings <= st.pings);
  CHECK(srv.counters().pongs >= 2);
  CHECK(st.ping_rtt_ms > 0.0);
  CHECK_FALSE(st.pong_overdue);
  src->stop();
}
