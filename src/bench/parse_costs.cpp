#include "skein/bench/parse_costs.hpp"

#include <memory>
#include <string>
#include <string_view>

#include "skein/bench/stats.hpp"
#include "skein/mocap/natnet.hpp"
#include "skein/mocap/vrpn.hpp"
#include "skein/rt/clock.hpp"
#include "skein/sim/natnet_server.hpp"
#include "skein/sim/vrpn_server.hpp"
#include "skein/tello/sdk.hpp"

namespace skein::bench {

namespace {

template <typename F>
double ns_per_call(F&& f, long iters) {
  for (long k = 0; k < iters / 10; ++k) f();  // warm up
  const std::int64_t t0 = rt::mono_ns();
  for (long k = 0; k < iters; ++k) f();
  return static_cast<double>(rt::mono_ns() - t0) / static_cast<double>(iters);
}

}  // namespace

nlohmann::json parse_costs() {
  nlohmann::json j;
  // NatNet 3.0 FRAMEOFDATA with the decoder's capacity of rigid bodies, encoded by the sim.
  {
    sim::FrameIn f;
    f.frame = 42;
    const int bodies = static_cast<int>(mocap::natnet::Frame::kMaxBodies);
    for (int i = 1; i <= bodies; ++i) {
      sim::NatNetFrameBody b;
      b.id = i;
      b.position = core::Vec3(0.1 * i, -0.2 * i, 1.0);
      f.bodies.push_back(b);
    }
    const auto pkt = sim::encode_frame(mocap::natnet::Version{3, 0}, f);
    auto frame = std::make_unique<mocap::natnet::Frame>();
    long bad = 0;
    const double ns = ns_per_call(
        [&] {
          if (mocap::natnet::decode_frame(pkt, mocap::natnet::Version{3, 0}, *frame).code !=
              mocap::natnet::Errc::ok)
            ++bad;
        },
        20000);
    if (bad || frame->n_bodies != static_cast<std::size_t>(bodies))
      j["natnet_error"] = "decode failed";
    j["natnet_per_body"] = r1(ns / bodies);
    j["natnet_frame_bodies"] = bodies;
  }
  // VRPN: framing + Pos_Quat body of one tracker message.
  {
    const auto msg = sim::VrpnServer::encode_pos_quat(3, 5, core::Vec3(1, 2, 3),
                                                      core::Quat::Identity(), 1, 2, 7);
    mocap::vrpn::Message m;
    mocap::vrpn::PosQuat pq;
    std::string_view err;
    long bad = 0;
    const double ns = ns_per_call(
        [&] {
          if (mocap::vrpn::parse_message(msg, m, err) != mocap::vrpn::Parse::ok ||
              !mocap::vrpn::parse_pos_quat(m.body, pq, err))
            ++bad;
        },
        1'000'000);
    if (bad) j["vrpn_error"] = "decode failed";
    j["vrpn_per_message"] = r1(ns);
  }
  // Tello SDK 2.0 state datagram.
  {
    const std::string s =
        "mid:-1;x:0;y:0;z:0;mpry:0,0,0;pitch:1;roll:-2;yaw:37;vgx:0;vgy:0;vgz:0;templ:62;"
        "temph:65;tof:101;h:100;bat:87;baro:123.45;time:12;agx:-3.00;agy:1.00;agz:-999.00;\r\n";
    tello::StateSample out;
    long bad = 0;
    const double ns = ns_per_call(
        [&] {
          if (!tello::parse_state(s, out)) ++bad;
        },
        1'000'000);
    if (bad) j["tello_error"] = "parse failed";
    j["tello_state"] = r1(ns);
  }
  return j;
}

}  // namespace skein::bench
