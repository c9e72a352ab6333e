// The NatNet decoder against REAL Motive 2.1 / NatNet 3.0 packets (shared/natnet-captures/):
// the single-packet files, and every frame of a whole-connection pcapng checked against what
// OptiTrack's own SampleClient printed for it. Skips (with a message) where the folder is absent.
#include <catch2/catch.hpp>

#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "pcapng.hpp"
#include "skein/mocap/natnet.hpp"

namespace nn = skein::mocap::natnet;

namespace {

const std::string kDir = std::string(SKEIN_SHARED_DIR) + "/natnet-captures/";

bool have_captures() {
  if (std::filesystem::exists(kDir + "traffic.pcapng")) return true;
  WARN("SKIPPED: " << kDir << " is absent; real-capture tests not run");
  return false;
}

std::vector<std::uint8_t> load(const std::string& name) {
  std::ifstream f(kDir + name, std::ios::binary);
  REQUIRE(f.good());
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

const nn::Version k30{3, 0};

}  // namespace

TEST_CASE("natnet capture: SERVERINFO from Motive 2.1", "[natnet][capture]") {
  if (!have_captures()) return;
  const auto pkt = load("serverinfo_packet_v3.bin");
  REQUIRE(pkt.size() == 283);
  nn::ServerInfo si;
  const nn::Error e = nn::decode_server_info(pkt, si);
  INFO(e.message());
  REQUIRE_FALSE(e);
  CHECK(si.name == "Motive");
  CHECK(si.app_version == std::array<std::uint8_t, 4>{2, 1, 0, 0});
  CHECK(si.natnet_version == std::array<std::uint8_t, 4>{3, 0, 0, 0});
  CHECK(si.version() == nn::Version{3, 0});
  CHECK(si.clock_hz == 3312787u);
  CHECK(si.data_port == 1511);
  CHECK(si.multicast);
  CHECK(si.multicast_address() == "239.255.42.99");
  CHECK_FALSE(si.legacy);

  // The pre-3.0 form: only the first 264 payload bytes.
  std::vector<std::uint8_t> legacy(pkt.begin(), pkt.begin() + 4 + 264);
  legacy[2] = 264 & 0xff;
  legacy[3] = 264 >> 8;
  nn::ServerInfo old;
  REQUIRE_FALSE(nn::decode_server_info(legacy, old));
  CHECK(old.legacy);
  CHECK(old.name == "Motive");
  CHECK(old.clock_hz == 0);
  CHECK(old.version() == nn::Version{3, 0});

  // Any other size is refused.
  std::vector<std::uint8_t> odd(pkt.begin(), pkt.end() - 1);
  odd[2] = 278 & 0xff;
  odd[3] = 278 >> 8;
  CHECK(nn::decode_server_info(odd, old).code == nn::Errc::length_mismatch);
}

TEST_CASE("natnet capture: MODELDEF maps RaceQuad to id 2", "[natnet][capture]") {
  if (!have_captures()) return;
  const auto pkt = load("modeldef_packet_v3.bin");
  nn::ModelDef md;
  const nn::Error e = nn::decode_model_def(pkt, k30, md);
  INFO(e.message());
  REQUIRE_FALSE(e);
  CHECK(md.n_datasets == 3);
  REQUIRE(md.rigid_bodies.size() == 1);
  CHECK(md.rigid_bodies[0].name == "RaceQuad");
  CHECK(md.rigid_bodies[0].id == 2);
  CHECK(md.rigid_bodies[0].parent_id == -1);
  CHECK(md.rigid_bodies[0].offset == std::array<float, 3>{0, 0, 0});
  CHECK(md.rigid_bodies[0].n_markers == 5);
  CHECK(md.marker_sets == std::vector<std::string>{"RaceQuad", "all"});
}

TEST_CASE("natnet capture: FRAMEOFDATA frame 162734", "[natnet][capture]") {
  if (!have_captures()) return;
  const auto pkt = load("mocapframe_packet_v3.bin");
  REQUIRE(pkt.size() == 336);
  auto f = std::make_unique<nn::Frame>();
  const nn::Error e = nn::decode_frame(pkt, k30, *f);
  INFO(e.message());
  REQUIRE_FALSE(e);
  CHECK(f->frame_number == 162734);
  REQUIRE(f->n_bodies == 1);
  const nn::RigidBody& b = f->bodies[0];
  CHECK(b.id == 2);
  CHECK(b.x == Approx(0.174).margin(5e-4));
  CHECK(b.y == Approx(1.447).margin(5e-4));
  CHECK(b.z == Approx(-0.734).margin(5e-4));
  CHECK(b.qx == Approx(-0.055).margin(5e-4));
  CHECK(b.qy == Approx(0.510).margin(5e-4));
  CHECK(b.qz == Approx(0.044).margin(5e-4));
  CHECK(b.qw == Approx(-0.857).margin(5e-4));
  CHECK(b.mean_error == Approx(5.2e-4).margin(5e-6));
  CHECK(b.params == 1);
  CHECK(b.tracking_valid());
  // frameParams sits at payload offset nDataBytes - 6 (datagram offset size - 6).
  std::int16_t fp;
  std::memcpy(&fp, pkt.data() + pkt.size() - 6, 2);
  CHECK(f->frame_params == fp);
  CHECK(f->transmit > f->mid_exposure);
}

TEST_CASE("natnet capture: occluded marker is not a lost body", "[natnet][capture]") {
  if (!have_captures()) return;
  const auto pkt = load("mocapframe_packet_occluded_v3.bin");
  auto f = std::make_unique<nn::Frame>();
  const nn::Error e = nn::decode_frame(pkt, k30, *f);
  INFO(e.message());
  REQUIRE_FALSE(e);
  CHECK(f->frame_number == 269007);
  CHECK(f->n_marker_sets == 2);
  REQUIRE(f->n_bodies == 1);
  CHECK(f->bodies[0].id == 7);
  CHECK(f->bodies[0].x == Approx(-0.154).margin(5e-4));
  CHECK(f->bodies[0].y == Approx(0.283).margin(5e-4));
  CHECK(f->bodies[0].z == Approx(0.471).margin(5e-4));
  CHECK(f->bodies[0].tracking_valid());
  REQUIRE(f->n_labeled == 4);
  int occluded = 0;
  for (std::size_t i = 0; i < f->n_labeled; ++i) {
    if (f->labeled[i].occluded()) {
      ++occluded;
      CHECK(f->labeled[i].marker_id() == 2);
    }
  }
  CHECK(occluded == 1);
}

namespace {

struct PrintedBody {
  int id = 0;
  double err = 0;
  int valid = 0;
  double v[7] = {};
};
struct PrintedMarker {
  int model = 0, marker = 0, occluded = 0;
  double size = 0, pos[3] = {};
};
struct PrintedFrame {
  int id = 0;
  double timestamp = 0, software_ms = 0, system_ms = 0;
  int other = -1, skeletons = -1, force_plates = -1, devices = -1;
  std::vector<PrintedBody> bodies;
  std::vector<PrintedMarker> markers;
};

// Reads SampleClient_output.txt (the format of NatNet SDK 3.0's SampleClient).
std::vector<PrintedFrame> read_sample_client_output() {
  std::ifstream f(kDir + "SampleClient_output.txt");
  REQUIRE(f.good());
  std::vector<PrintedFrame> out;
  std::string line;
  while (std::getline(f, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    double d;
    int n;
    if (std::sscanf(line.c_str(), "FrameID : %d", &n) == 1) {
      out.emplace_back().id = n;
      continue;
    }
    if (out.empty()) continue;
    PrintedFrame* cur = &out.back();
    if (std::sscanf(line.c_str(), "Timestamp : %lf", &d) == 1) {
      cur->timestamp = d;
    } else if (std::sscanf(line.c_str(), "Software latency : %lf", &d) == 1) {
      cur->software_ms = d;
    } else if (std::sscanf(line.c_str(), "System latency : %lf", &d) == 1) {
      cur->system_ms = d;
    } else if (std::sscanf(line.c_str(), "Other Markers [Count=%d", &n) == 1) {
      cur->other = n;
    } else if (std::sscanf(line.c_str(), "Skeletons [Count=%d", &n) == 1) {
      cur->skeletons = n;
    } else if (std::sscanf(line.c_str(), "Force Plate [Count=%d", &n) == 1) {
      cur->force_plates = n;
    } else if (std::sscanf(line.c_str(), "Device [Count=%d", &n) == 1) {
      cur->devices = n;
    } else if (PrintedBody b; std::sscanf(line.c_str(), "Rigid Body [ID=%d Error=%lf Valid=%d",
                                          &b.id, &b.err, &b.valid) == 3) {
      cur->bodies.push_back(b);
    } else if (line.size() > 1 && line[0] == '\t' && (std::isdigit(line[1]) || line[1] == '-') &&
               !cur->bodies.empty()) {
      PrintedBody& b = cur->bodies.back();
      REQUIRE(std::sscanf(line.c_str(), "%lf %lf %lf %lf %lf %lf %lf", &b.v[0], &b.v[1], &b.v[2],
                          &b.v[3], &b.v[4], &b.v[5], &b.v[6]) == 7);
    } else if (PrintedMarker m; std::sscanf(line.c_str(),
                                            "Labeled Marker [ModelID=%d, MarkerID=%d, "
                                            "Occluded=%d, PCSolved=%*d, ModelSolved=%*d] "
                                            "[size=%lf] [pos=%lf,%lf,%lf]",
                                            &m.model, &m.marker, &m.occluded, &m.size, &m.pos[0],
                                            &m.pos[1], &m.pos[2]) == 7) {
      cur->markers.push_back(m);
    }
  }
  return out;
}

// Printed with "%.2f": the decoded value must round to the printed one.
bool printed_as(double decoded, double printed) {
  return std::fabs(decoded - printed) <= 0.0051;
}

}  // namespace

TEST_CASE("natnet capture: every frame of traffic.pcapng matches SampleClient",
          "[natnet][capture]") {
  if (!have_captures()) return;
  const auto datagrams = skein::test::read_pcapng_udp(kDir + "traffic.pcapng");
  REQUIRE_FALSE(datagrams.empty());

  // The server's clock frequency comes from the SERVERINFO in the same capture.
  std::uint64_t clock_hz = 0;
  std::map<int, std::size_t> frame_index;  // frame id -> index into decoded
  std::vector<std::unique_ptr<nn::Frame>> decoded;
  int server_infos = 0, model_defs = 0, malformed = 0;
  for (const auto& d : datagrams) {
    nn::Header h;
    REQUIRE_FALSE(nn::read_header(d.payload, h));  // every NatNet datagram has a sane length
    if (h.id == nn::kServerInfo) {
      nn::ServerInfo si;
      REQUIRE_FALSE(nn::decode_server_info(d.payload, si));
      CHECK(si.version() == k30);
      clock_hz = si.clock_hz;
      ++server_infos;
    } else if (h.id == nn::kModelDef) {
      nn::ModelDef md;  // SampleClient printed: RaceQuad id 2, parent -1, 5 markers; 2 sets
      REQUIRE_FALSE(nn::decode_model_def(d.payload, k30, md));
      REQUIRE(md.rigid_bodies.size() == 1);
      CHECK(md.rigid_bodies[0].name == "RaceQuad");
      CHECK(md.rigid_bodies[0].id == 2);
      CHECK(md.rigid_bodies[0].n_markers == 5);
      CHECK(md.marker_sets == std::vector<std::string>{"RaceQuad", "all"});
      ++model_defs;
    } else if (h.id == nn::kFrameOfData) {
      auto f = std::make_unique<nn::Frame>();
      const nn::Error e = nn::decode_frame(d.payload, k30, *f);
      if (e) {
        ++malformed;
        UNSCOPED_INFO("frame error: " << e.message());
        continue;
      }
      frame_index[f->frame_number] = decoded.size();
      decoded.push_back(std::move(f));
    }
  }
  CHECK(malformed == 0);
  REQUIRE(server_infos >= 1);
  CHECK(model_defs >= 1);
  REQUIRE(clock_hz == 3312787u);

  const auto printed = read_sample_client_output();
  REQUIRE(printed.size() == 251);
  std::size_t matched = 0;
  for (const PrintedFrame& p : printed) {
    INFO("frame " << p.id);
    const auto it = frame_index.find(p.id);
    REQUIRE(it != frame_index.end());
    const nn::Frame& f = *decoded[it->second];
    CHECK(printed_as(f.timestamp, p.timestamp));
    const double sw_ms = static_cast<double>(f.transmit - f.data_received) * 1000.0 / clock_hz;
    CHECK(printed_as(sw_ms, p.software_ms));
    CHECK(printed_as(f.system_latency_s(clock_hz) * 1000.0, p.system_ms));
    CHECK(f.n_unlabeled == p.other);
    CHECK(f.n_skeletons == p.skeletons);
    CHECK(f.n_force_plates == p.force_plates);
    CHECK(f.n_devices == p.devices);
    REQUIRE(f.n_bodies == p.bodies.size());
    for (std::size_t i = 0; i < f.n_bodies; ++i) {
      const nn::RigidBody& b = f.bodies[i];
      const PrintedBody& pb = p.bodies[i];
      CHECK(b.id == pb.id);
      CHECK(static_cast<int>(b.tracking_valid()) == pb.valid);
      CHECK(printed_as(b.mean_error, pb.err));
      const float v[7] = {b.x, b.y, b.z, b.qx, b.qy, b.qz, b.qw};
      for (int k = 0; k < 7; ++k) CHECK(printed_as(v[k], pb.v[k]));
    }
    REQUIRE(f.n_labeled == p.markers.size());
    for (std::size_t i = 0; i < f.n_labeled; ++i) {
      const nn::LabeledMarker& m = f.labeled[i];
      const PrintedMarker& pm = p.markers[i];
      CHECK(m.model_id() == pm.model);
      CHECK(m.marker_id() == pm.marker);
      CHECK(static_cast<int>(m.occluded()) == pm.occluded);
      CHECK(printed_as(m.size, pm.size));
      CHECK(printed_as(m.x, pm.pos[0]));
      CHECK(printed_as(m.y, pm.pos[1]));
      CHECK(printed_as(m.z, pm.pos[2]));
    }
    ++matched;
  }
  CHECK(matched == printed.size());
}
