// Fuzz target: the NatNet decoder (mocap/natnet.hpp) on hostile datagrams, in every stream
// version it accepts. Input: byte 0 picks the version (kVersions, or an unsupported one), the
// rest is one UDP payload, header included. Each decoder runs on it; properties beyond "no
// crash": errors carry a message and an offset inside the datagram, counts are bounded by the
// datagram size, the frame's stored bodies/markers are min(total, capacity), an unsupported
// version is refused.
#include <cstddef>
#include <cstdint>
#include <span>

#include "skein/mocap/natnet.hpp"
#include "tests/fuzz/check.hpp"

namespace nn = skein::mocap::natnet;

namespace {

// The versions the decoder supports (3.0 .. 4.x; 4.2 adds a body offset quaternion), then two
// it must refuse.
constexpr nn::Version kVersions[] = {{3, 0}, {3, 1}, {4, 0}, {4, 1}, {4, 2}, {2, 9}, {5, 0}};
constexpr std::size_t kNumVersions = sizeof kVersions / sizeof kVersions[0];

void check_error(const nn::Error& e, std::size_t size) {
  if (!e) return;
  FUZZ_CHECK(e.field != nullptr && e.field[0] != '\0');
  FUZZ_CHECK(e.offset <= size);
  FUZZ_CHECK(!e.message().empty());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const nn::Version v = kVersions[data[0] % kNumVersions];
  const std::span<const std::uint8_t> packet(data + 1, size - 1);
  const std::size_t n = packet.size();

  nn::Header h;
  const nn::Error he = nn::read_header(packet, h);
  check_error(he, n);
  if (!he) FUZZ_CHECK(std::size_t{h.n_bytes} + 4 == n);

  static nn::Frame frame;  // 18 KB: not on the stack
  const nn::Error fe = nn::decode_frame(packet, v, frame);
  check_error(fe, n);
  if (!he && h.id == nn::kFrameOfData && !v.supported())
    FUZZ_CHECK(fe.code == nn::Errc::unsupported_version);
  if (!fe) {
    FUZZ_CHECK(v.supported() && !he && h.id == nn::kFrameOfData);
    FUZZ_CHECK(frame.n_bodies_total >= 0 && frame.n_labeled_total >= 0);
    FUZZ_CHECK(static_cast<std::size_t>(frame.n_bodies_total) * nn::kRigidBodyBytes <= n);
    FUZZ_CHECK(static_cast<std::size_t>(frame.n_labeled_total) * 26 <= n);
    FUZZ_CHECK(frame.n_bodies ==
               std::min<std::size_t>(static_cast<std::size_t>(frame.n_bodies_total),
                                     nn::Frame::kMaxBodies));
    FUZZ_CHECK(frame.n_labeled ==
               std::min<std::size_t>(static_cast<std::size_t>(frame.n_labeled_total),
                                     nn::Frame::kMaxLabeled));
    for (std::int32_t c : {frame.n_marker_sets, frame.n_unlabeled, frame.n_skeletons,
                           frame.n_assets, frame.n_force_plates, frame.n_devices}) {
      FUZZ_CHECK(c >= 0);
      FUZZ_CHECK(static_cast<std::size_t>(c) <= n);
    }
    if (!v.has_byte_counts()) FUZZ_CHECK(frame.n_assets == 0 && frame.precision_secs == 0);
    (void)frame.system_latency_s(10'000'000);
  }

  nn::ModelDef md;
  const nn::Error me = nn::decode_model_def(packet, v, md);
  check_error(me, n);
  if (!me) {
    FUZZ_CHECK(v.supported() && h.id == nn::kModelDef);
    FUZZ_CHECK(md.n_datasets >= 0);
    FUZZ_CHECK(md.rigid_bodies.size() + md.marker_sets.size() <=
               static_cast<std::size_t>(md.n_datasets));
    FUZZ_CHECK(static_cast<std::size_t>(md.n_datasets) * 4 <= n);
    for (const auto& b : md.rigid_bodies) {
      FUZZ_CHECK(b.name.size() < n && b.n_markers >= 0);
      FUZZ_CHECK(static_cast<std::size_t>(b.n_markers) * 16 <= n);
    }
  }

  // CONNECT as the sim's strict server reads it: a full sender record or an error.
  nn::SenderInfo sender;
  const nn::Error ce = nn::decode_connect(packet, sender);
  check_error(ce, n);
  if (!ce) {
    FUZZ_CHECK(h.id == nn::kConnect && n >= 4 + nn::kConnectPayload);
    FUZZ_CHECK(sender.name.size() < nn::kSenderNameBytes);
  }

  nn::ServerInfo si;
  const nn::Error se = nn::decode_server_info(packet, si);
  check_error(se, n);
  if (!se) {
    FUZZ_CHECK(h.id == nn::kServerInfo);
    FUZZ_CHECK(n == 4 + nn::kServerInfoPayload || n == 4 + nn::kServerInfoLegacyPayload);
    FUZZ_CHECK(si.legacy == (n == 4 + nn::kServerInfoLegacyPayload));
    FUZZ_CHECK(si.name.size() < 256 && si.name.find('\0') == std::string::npos);
    if (si.legacy) FUZZ_CHECK(si.clock_hz == 0 && si.data_port == 0 && !si.multicast);
    FUZZ_CHECK(!si.multicast_address().empty());
  }
  return 0;
}
