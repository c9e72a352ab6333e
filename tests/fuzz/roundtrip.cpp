// Fuzz target: decode(encode(x)) == x for the sim's wire encoders (sim/natnet_server.hpp,
// sim/vrpn_server.hpp) and the daemon-side decoders (mocap/natnet.hpp, mocap/vrpn.hpp). The
// input bytes choose x: a NatNet version, a FRAMEOFDATA (bodies, marker sets, unlabeled and
// labeled markers, timestamps), SERVERINFO and MODELDEF contents, and a VRPN Pos_Quat plus a
// sender description. The encoders are written independently of the decoders, so any field
// that does not come back identical is a disagreement about the wire format.
#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "skein/mocap/natnet.hpp"
#include "skein/mocap/vrpn.hpp"
#include "skein/sim/natnet_server.hpp"
#include "skein/sim/vrpn_server.hpp"
#include "tests/fuzz/check.hpp"

namespace nn = skein::mocap::natnet;
namespace vrpn = skein::mocap::vrpn;
namespace sim = skein::sim;

namespace {

constexpr nn::Version kVersions[] = {{3, 0}, {3, 1}, {4, 0}, {4, 1}, {4, 2}};

// Equal as the wire carries them: bit-identical, or both NaN (a signalling NaN may come back
// quiet through the double the encoder goes through).
bool same_float(float a, float b) {
  return (std::isnan(a) && std::isnan(b)) || std::memcmp(&a, &b, sizeof a) == 0;
}

float any_float(FuzzedDataProvider& in) {
  const auto bits = in.ConsumeIntegral<std::uint32_t>();
  float f;
  std::memcpy(&f, &bits, sizeof f);
  return f;
}

std::array<float, 3> any_xyz(FuzzedDataProvider& in) {
  return {any_float(in), any_float(in), any_float(in)};
}

void natnet_frame(FuzzedDataProvider& in, nn::Version v) {
  sim::FrameIn f;
  f.frame = in.ConsumeIntegral<std::int32_t>();
  const std::size_t n_bodies = in.ConsumeIntegralInRange<std::size_t>(0, 300);
  for (std::size_t i = 0; i < n_bodies && in.remaining_bytes() > 0; ++i) {
    sim::NatNetFrameBody b;
    b.id = in.ConsumeIntegral<std::int32_t>();
    const auto p = any_xyz(in);
    b.position = {p[0], p[1], p[2]};
    b.orientation = skein::core::Quat(any_float(in), any_float(in), any_float(in), any_float(in));
    b.mean_error = any_float(in);
    b.valid = in.ConsumeBool();
    f.bodies.push_back(b);
  }
  const std::size_t n_sets = in.ConsumeIntegralInRange<std::size_t>(0, 4);
  for (std::size_t i = 0; i < n_sets; ++i) {
    sim::NatNetMarkerSet ms;
    ms.name = in.ConsumeRandomLengthString(32);
    ms.name.erase(std::find(ms.name.begin(), ms.name.end(), '\0'), ms.name.end());
    const std::size_t nm = in.ConsumeIntegralInRange<std::size_t>(0, 8);
    for (std::size_t k = 0; k < nm; ++k) ms.markers.push_back(any_xyz(in));
    f.marker_sets.push_back(ms);
  }
  const std::size_t n_unl = in.ConsumeIntegralInRange<std::size_t>(0, 8);
  for (std::size_t k = 0; k < n_unl; ++k) f.unlabeled.push_back(any_xyz(in));
  const std::size_t n_lab = in.ConsumeIntegralInRange<std::size_t>(0, 300);
  for (std::size_t k = 0; k < n_lab && in.remaining_bytes() > 0; ++k) {
    sim::NatNetLabeledMarker m;
    m.id = in.ConsumeIntegral<std::int32_t>();
    m.position = any_xyz(in);
    m.size = any_float(in);
    m.params = in.ConsumeIntegral<std::int16_t>();
    m.residual = any_float(in);
    f.labeled.push_back(m);
  }
  f.timecode = in.ConsumeIntegral<std::uint32_t>();
  f.timecode_sub = in.ConsumeIntegral<std::uint32_t>();
  f.timestamp = in.ConsumeFloatingPoint<double>();
  f.mid_exposure = in.ConsumeIntegral<std::uint64_t>();
  f.data_received = in.ConsumeIntegral<std::uint64_t>();
  f.transmit = in.ConsumeIntegral<std::uint64_t>();
  f.precision_secs = in.ConsumeIntegral<std::uint32_t>();
  f.precision_frac = in.ConsumeIntegral<std::uint32_t>();
  f.frame_params = in.ConsumeIntegral<std::int16_t>();

  std::vector<std::uint8_t> pkt;
  try {
    pkt = sim::encode_frame(v, f);
  } catch (const std::invalid_argument&) {
    return;  // too big for one datagram: refused by the encoder, nothing to decode
  }
  static nn::Frame out;
  const nn::Error e = nn::decode_frame(pkt, v, out);
  if (e) std::fprintf(stderr, "decode_frame: %s\n", e.message().c_str());
  FUZZ_CHECK(!e);
  FUZZ_CHECK(out.frame_number == f.frame);
  FUZZ_CHECK(out.n_marker_sets == static_cast<std::int32_t>(f.marker_sets.size()));
  FUZZ_CHECK(out.n_unlabeled == static_cast<std::int32_t>(f.unlabeled.size()));
  FUZZ_CHECK(out.n_bodies_total == static_cast<std::int32_t>(f.bodies.size()));
  FUZZ_CHECK(out.n_bodies == std::min(f.bodies.size(), nn::Frame::kMaxBodies));
  for (std::size_t i = 0; i < out.n_bodies; ++i) {
    const nn::RigidBody& b = out.bodies[i];
    const sim::NatNetFrameBody& w = f.bodies[i];
    FUZZ_CHECK(b.id == w.id);
    FUZZ_CHECK(same_float(b.x, static_cast<float>(w.position.x())));
    FUZZ_CHECK(same_float(b.y, static_cast<float>(w.position.y())));
    FUZZ_CHECK(same_float(b.z, static_cast<float>(w.position.z())));
    FUZZ_CHECK(same_float(b.qx, static_cast<float>(w.orientation.x())));
    FUZZ_CHECK(same_float(b.qy, static_cast<float>(w.orientation.y())));
    FUZZ_CHECK(same_float(b.qz, static_cast<float>(w.orientation.z())));
    FUZZ_CHECK(same_float(b.qw, static_cast<float>(w.orientation.w())));
    FUZZ_CHECK(same_float(b.mean_error, w.mean_error));
    FUZZ_CHECK(b.tracking_valid() == w.valid);
  }
  FUZZ_CHECK(out.n_labeled_total == static_cast<std::int32_t>(f.labeled.size()));
  FUZZ_CHECK(out.n_labeled == std::min(f.labeled.size(), nn::Frame::kMaxLabeled));
  for (std::size_t i = 0; i < out.n_labeled; ++i) {
    const nn::LabeledMarker& m = out.labeled[i];
    const sim::NatNetLabeledMarker& w = f.labeled[i];
    FUZZ_CHECK(m.id == w.id && m.params == w.params);
    FUZZ_CHECK(same_float(m.x, w.position[0]) && same_float(m.y, w.position[1]) &&
               same_float(m.z, w.position[2]));
    FUZZ_CHECK(same_float(m.size, w.size) && same_float(m.residual, w.residual));
  }
  FUZZ_CHECK(out.n_skeletons == 0 && out.n_assets == 0 && out.n_force_plates == 0 &&
             out.n_devices == 0);
  FUZZ_CHECK(out.timecode == f.timecode && out.timecode_sub == f.timecode_sub);
  FUZZ_CHECK(std::memcmp(&out.timestamp, &f.timestamp, sizeof f.timestamp) == 0);
  FUZZ_CHECK(out.mid_exposure == f.mid_exposure && out.data_received == f.data_received &&
             out.transmit == f.transmit);
  if (v.has_byte_counts())
    FUZZ_CHECK(out.precision_secs == f.precision_secs && out.precision_frac == f.precision_frac);
  else
    FUZZ_CHECK(out.precision_secs == 0 && out.precision_frac == 0);
  FUZZ_CHECK(out.frame_params == f.frame_params);
}

void natnet_server_info(FuzzedDataProvider& in, nn::Version v) {
  sim::ServerInfoIn s;
  s.name = in.ConsumeRandomLengthString(300);
  s.app_version = {in.ConsumeIntegral<std::uint8_t>(), in.ConsumeIntegral<std::uint8_t>(),
                   in.ConsumeIntegral<std::uint8_t>(), in.ConsumeIntegral<std::uint8_t>()};
  s.version = v;
  s.clock_hz = in.ConsumeIntegral<std::uint64_t>();
  s.data_port = in.ConsumeIntegral<std::uint16_t>();
  s.multicast = in.ConsumeBool();
  s.multicast_group = {in.ConsumeIntegral<std::uint8_t>(), in.ConsumeIntegral<std::uint8_t>(),
                       in.ConsumeIntegral<std::uint8_t>(), in.ConsumeIntegral<std::uint8_t>()};
  const auto pkt = sim::encode_server_info(s);
  nn::ServerInfo out;
  const nn::Error e = nn::decode_server_info(pkt, out);
  if (e) std::fprintf(stderr, "decode_server_info: %s\n", e.message().c_str());
  FUZZ_CHECK(!e);
  // The name field is 256 bytes with its NUL: at most 255 characters, up to the first NUL.
  std::string want = s.name.substr(0, 255);
  want.erase(std::find(want.begin(), want.end(), '\0'), want.end());
  FUZZ_CHECK(out.name == want);
  FUZZ_CHECK(out.app_version == s.app_version);
  FUZZ_CHECK(out.version() == v);
  FUZZ_CHECK(!out.legacy && out.clock_hz == s.clock_hz && out.data_port == s.data_port);
  FUZZ_CHECK(out.multicast == s.multicast && out.multicast_group == s.multicast_group);
}

void natnet_model_def(FuzzedDataProvider& in, nn::Version v) {
  std::vector<sim::NatNetModel> models(in.ConsumeIntegralInRange<std::size_t>(0, 16));
  for (auto& m : models) {
    m.name = in.ConsumeRandomLengthString(64);
    m.name.erase(std::find(m.name.begin(), m.name.end(), '\0'), m.name.end());
    m.id = in.ConsumeIntegral<std::int32_t>();
  }
  const auto pkt = sim::encode_model_def(v, models);
  nn::ModelDef out;
  const nn::Error e = nn::decode_model_def(pkt, v, out);
  if (e) std::fprintf(stderr, "decode_model_def: %s\n", e.message().c_str());
  FUZZ_CHECK(!e);
  FUZZ_CHECK(out.n_datasets == static_cast<std::int32_t>(models.size()));
  FUZZ_CHECK(out.marker_sets.empty() && out.rigid_bodies.size() == models.size());
  for (std::size_t i = 0; i < models.size(); ++i) {
    FUZZ_CHECK(out.rigid_bodies[i].name == models[i].name);
    FUZZ_CHECK(out.rigid_bodies[i].id == models[i].id);
    FUZZ_CHECK(out.rigid_bodies[i].parent_id == -1 && out.rigid_bodies[i].n_markers == 0);
  }
}

void vrpn_messages(FuzzedDataProvider& in) {
  const auto sender = in.ConsumeIntegral<std::int32_t>();
  const auto type = in.ConsumeIntegral<std::int32_t>();
  const auto sec = in.ConsumeIntegral<std::int32_t>();
  const auto usec = in.ConsumeIntegral<std::int32_t>();
  const auto seq = in.ConsumeIntegral<std::int32_t>();
  const skein::core::Vec3 p(in.ConsumeFloatingPoint<double>(), in.ConsumeFloatingPoint<double>(),
                            in.ConsumeFloatingPoint<double>());
  const skein::core::Quat q(in.ConsumeProbability<double>() * 2 - 1,
                            in.ConsumeProbability<double>() * 2 - 1,
                            in.ConsumeProbability<double>() * 2 - 1, 1.0);
  std::string name = in.ConsumeRandomLengthString(200);
  name.erase(std::find(name.begin(), name.end(), '\0'), name.end());

  std::vector<std::uint8_t> stream =
      sim::VrpnServer::encode_pos_quat(sender, type, p, q, sec, usec, seq);
  const auto desc =
      sim::VrpnServer::encode_description(vrpn::kSenderDescription, sender, name, sec, usec, seq);
  stream.insert(stream.end(), desc.begin(), desc.end());

  std::string_view err;
  vrpn::Message m;
  FUZZ_CHECK(vrpn::parse_message(stream, m, err) == vrpn::Parse::ok);
  FUZZ_CHECK(m.header.sender == sender && m.header.type == type && m.header.sec == sec &&
             m.header.usec == usec && m.header.sequence == seq);
  vrpn::PosQuat pq;
  FUZZ_CHECK(vrpn::parse_pos_quat(m.body, pq, err));
  FUZZ_CHECK(pq.sensor == 0);
  for (int i = 0; i < 3; ++i) FUZZ_CHECK(pq.pos[i] == p[i]);
  FUZZ_CHECK(pq.quat[0] == q.x() && pq.quat[1] == q.y() && pq.quat[2] == q.z() &&
             pq.quat[3] == q.w());

  vrpn::Message d;
  FUZZ_CHECK(vrpn::parse_message(std::span<const std::uint8_t>(stream).subspan(m.consumed), d,
                                 err) == vrpn::Parse::ok);
  FUZZ_CHECK(m.consumed + d.consumed == stream.size());
  FUZZ_CHECK(d.header.type == vrpn::kSenderDescription && d.header.sender == sender);
  std::string_view got;
  const bool ok = vrpn::parse_description(d.body, got, err);
  FUZZ_CHECK(ok == !name.empty());  // an empty name is refused by the decoder
  if (ok) FUZZ_CHECK(got == name);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  const nn::Version v = kVersions[in.ConsumeIntegralInRange<std::size_t>(0, 4)];
  switch (in.ConsumeIntegralInRange<int>(0, 3)) {
    case 0:
      natnet_frame(in, v);
      break;
    case 1:
      natnet_server_info(in, v);
      break;
    case 2:
      natnet_model_def(in, v);
      break;
    default:
      vrpn_messages(in);
      break;
  }
  return 0;
}
