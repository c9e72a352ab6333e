// Writes the binary seed corpora of the fuzz targets (tests/fuzz/corpus/<target>/): the real
// Motive captures (shared/natnet-captures/*.bin and the FRAMEOFDATA/MODELDEF/SERVERINFO
// datagrams of traffic.pcapng) with a version byte in front, the sim's own NatNet datagrams in
// every version, and VRPN streams as the sim emits them. Run once by hand (the seeds are
// committed): fuzz_make_seeds <shared dir> <corpus dir>. Text seeds: tests/fuzz/make_text_seeds.
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "skein/mocap/natnet.hpp"
#include "skein/mocap/vrpn.hpp"
#include "skein/sim/natnet_server.hpp"
#include "skein/sim/vrpn_server.hpp"
#include "tests/mocap/pcapng.hpp"

namespace fs = std::filesystem;
namespace nn = skein::mocap::natnet;
namespace sim = skein::sim;

namespace {

using Bytes = std::vector<std::uint8_t>;

void write(const fs::path& p, const Bytes& b) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary)
      .write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

Bytes read(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(f), {});
}

// The natnet target's version byte (index into its kVersions: 3.0, 3.1, 4.0, 4.1, 4.2).
Bytes with_version(std::uint8_t v, const Bytes& pkt) {
  Bytes b{v};
  b.insert(b.end(), pkt.begin(), pkt.end());
  return b;
}

sim::FrameIn sample_frame(int n_bodies) {
  sim::FrameIn f;
  f.frame = 4711;
  for (int i = 0; i < n_bodies; ++i) {
    sim::NatNetFrameBody b;
    b.id = i + 1;
    b.position = {0.5 * i, 1.2, -0.3 * i};
    b.orientation = skein::core::quat_from_yaw(0.1 * i);
    b.mean_error = 2e-4f;
    b.valid = i != 1;
    f.bodies.push_back(b);
  }
  f.marker_sets.push_back({"uav1", {{0.1f, 0.2f, 0.3f}, {0.4f, 0.5f, 0.6f}}});
  f.marker_sets.push_back({"all", {{0.1f, 0.2f, 0.3f}}});
  f.unlabeled.push_back({1.0f, 2.0f, 3.0f});
  f.labeled.push_back({(1 << 16) | 2, {0.1f, 0.2f, 0.3f}, 0.014f, 1, 3e-4f});
  f.timecode = 1;
  f.timestamp = 12.5;
  f.mid_exposure = 1'000'000;
  f.data_received = 1'001'000;
  f.transmit = 1'002'000;
  f.precision_secs = 1700000000;
  f.precision_frac = 12345;
  return f;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s <shared dir> <corpus dir>\n", argv[0]);
    return 2;
  }
  const fs::path shared = argv[1];
  const fs::path corpus = argv[2];

  // NatNet: the real captures as 3.0 (byte 0) and, for frames, as 3.1 (byte 1: same layout).
  const fs::path caps = shared / "natnet-captures";
  for (const auto& e : fs::directory_iterator(caps)) {
    if (e.path().extension() != ".bin") continue;
    const Bytes pkt = read(e.path());
    write(corpus / "natnet" / ("capture_" + e.path().stem().string()), with_version(0, pkt));
  }
  int n_pcap = 0;
  bool seen[16] = {};
  for (const auto& d : skein::test::read_pcapng_udp((caps / "traffic.pcapng").string())) {
    nn::Header h;
    if (nn::read_header(d.payload, h) || h.id >= 16 || seen[h.id]) continue;
    seen[h.id] = true;  // one datagram per message type
    write(corpus / "natnet" / ("pcap_msg" + std::to_string(h.id)), with_version(1, d.payload));
    ++n_pcap;
  }
  // The sim's datagrams in every version.
  const nn::Version versions[] = {{3, 0}, {3, 1}, {4, 0}, {4, 1}, {4, 2}};
  for (std::uint8_t i = 0; i < 5; ++i) {
    const nn::Version v = versions[i];
    const std::string tag = std::to_string(v.major) + "." + std::to_string(v.minor);
    write(corpus / "natnet" / ("sim_frame_" + tag),
          with_version(i, sim::encode_frame(v, sample_frame(3))));
    write(corpus / "natnet" / ("sim_frame_empty_" + tag),
          with_version(i, sim::encode_frame(v, sim::FrameIn{})));
    write(corpus / "natnet" / ("sim_modeldef_" + tag),
          with_version(i, sim::encode_model_def(v, {{"uav1", 1}, {"uav2", 2}})));
    sim::ServerInfoIn si;
    si.version = v;
    write(corpus / "natnet" / ("sim_serverinfo_" + tag),
          with_version(i, sim::encode_server_info(si)));
  }

  // VRPN: byte 0 seeds the chunking, then the server's stream: cookie, type and sender
  // descriptions, Pos_Quat messages (as VrpnServer::greet and send_frame write them).
  Bytes stream{7};
  const auto cookie = skein::mocap::vrpn::make_cookie();
  stream.insert(stream.end(), cookie.begin(), cookie.end());
  auto append = [&](const Bytes& m) { stream.insert(stream.end(), m.begin(), m.end()); };
  append(sim::VrpnServer::encode_description(skein::mocap::vrpn::kTypeDescription, 0,
                                             std::string(skein::mocap::vrpn::kPosQuatType), 0, 0,
                                             0));
  append(sim::VrpnServer::encode_description(skein::mocap::vrpn::kSenderDescription, 0, "uav1", 0,
                                             0, 1));
  append(sim::VrpnServer::encode_description(skein::mocap::vrpn::kSenderDescription, 1, "uav2", 0,
                                             0, 2));
  const Bytes greeting = stream;
  for (int k = 0; k < 3; ++k)
    for (int s = 0; s < 2; ++s)
      append(sim::VrpnServer::encode_pos_quat(s, 0, {0.1 * k, 1.0 + s, 0.5},
                                              skein::core::quat_from_yaw(0.2 * k), 1700000000,
                                              1000 * k, 3 + 2 * k + s));
  write(corpus / "vrpn" / "sim_stream", stream);
  write(corpus / "vrpn" / "sim_greeting", greeting);
  Bytes cut(stream.begin(), stream.end() - 13);  // ends inside a message
  cut[0] = 1;
  write(corpus / "vrpn" / "sim_stream_cut", cut);

  // Round trip: a few inputs for each branch (the bytes are the FuzzedDataProvider's).
  for (std::uint8_t branch = 0; branch < 4; ++branch)
    for (std::uint8_t v = 0; v < 5; ++v) {
      Bytes b(96);
      for (std::size_t k = 0; k < b.size(); ++k) b[k] = static_cast<std::uint8_t>(k * 37 + v);
      b[b.size() - 1] = v;       // FuzzedDataProvider reads integers from the end
      b[b.size() - 2] = branch;  // first the version, then the branch
      write(corpus / "roundtrip" / ("branch" + std::to_string(branch) + "_v" + std::to_string(v)),
            b);
    }
  std::printf("seeds written to %s (%d datagrams from traffic.pcapng)\n", corpus.c_str(), n_pcap);
  return 0;
}
