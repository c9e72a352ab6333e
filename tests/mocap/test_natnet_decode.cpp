// The NatNet decoder on byte vectors written here by hand from the protocol facts
// (shared/reference/mocap-protocols.md), NOT produced by the sim's encoder: NatNet 4.0 and 4.1
// frames with several bodies, 4.x model definitions, and hostile input (truncation at every
// offset, negative and huge counts, wrong nDataBytes, wrong 4.1 byte counts).
#include <catch2/catch.hpp>

#include <cstring>
#include <fstream>
#include <iterator>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "skein/mocap/natnet.hpp"

namespace nn = skein::mocap::natnet;

namespace {

// A hand-rolled little-endian byte list for the test vectors.
struct Bytes {
  std::vector<std::uint8_t> b;
  Bytes& u16(std::uint16_t v) { return raw(&v, 2); }
  Bytes& i16(std::int16_t v) { return raw(&v, 2); }
  Bytes& i32(std::int32_t v) { return raw(&v, 4); }
  Bytes& u32(std::uint32_t v) { return raw(&v, 4); }
  Bytes& u64(std::uint64_t v) { return raw(&v, 8); }
  Bytes& f32(float v) { return raw(&v, 4); }
  Bytes& f64(double v) { return raw(&v, 8); }
  Bytes& str(const char* s) { return raw(s, std::strlen(s) + 1); }
  Bytes& raw(const void* p, std::size_t n) {
    const auto* c = static_cast<const std::uint8_t*>(p);
    b.insert(b.end(), c, c + n);
    return *this;
  }
  std::size_t size() const { return b.size(); }
  // Sets nDataBytes = size - 4.
  std::vector<std::uint8_t> done() {
    const auto n = static_cast<std::uint16_t>(b.size() - 4);
    std::memcpy(b.data() + 2, &n, 2);
    return b;
  }
  void set_i32(std::size_t at, std::int32_t v) { std::memcpy(b.data() + at, &v, 4); }
};

void body(Bytes& b, std::int32_t id, float x, float y, float z, float qx, float qy, float qz,
          float qw, float err, std::int16_t params) {
  b.i32(id).f32(x).f32(y).f32(z).f32(qx).f32(qy).f32(qz).f32(qw).f32(err).i16(params);
}

// NatNet 4.0: 1 marker set (2 markers), 0 unlabeled, 3 bodies (id 9 not tracking), 1 skeleton
// with 1 bone, 2 labeled markers, 1 force plate (2 channels), 0 devices.
std::vector<std::uint8_t> frame_40() {
  Bytes b;
  b.u16(7).u16(0);
  b.i32(1001);
  b.i32(1).str("quad").i32(2).f32(1).f32(2).f32(3).f32(4).f32(5).f32(6);
  b.i32(0);
  b.i32(3);
  body(b, 1, 0.5f, 1.0f, -1.5f, 0, 0, 0, 1, 1e-4f, 1);
  body(b, 4, -2.0f, 0.25f, 3.0f, 0.5f, 0.5f, 0.5f, 0.5f, 2e-4f, 1);
  body(b, 9, 0, 0, 0, 0, 0, 0, 1, 0, 0);
  b.i32(1).i32(77).i32(1);
  body(b, 78, 9, 9, 9, 0, 0, 0, 1, 0, 1);
  b.i32(2);
  b.i32((1 << 16) | 3).f32(0.1f).f32(0.2f).f32(0.3f).f32(0.014f).i16(0x01).f32(0.001f);
  b.i32((1 << 16) | 4).f32(0.4f).f32(0.5f).f32(0.6f).f32(0.014f).i16(0x02).f32(0.002f);
  b.i32(1).i32(5).i32(2).i32(1).f32(10.0f).i32(2).f32(11.0f).f32(12.0f);
  b.i32(0);
  b.u32(0x01020304).u32(5).f64(12.5).u64(1000).u64(1500).u64(2000).i16(0x01).i32(0);
  return b.done();
}

// NatNet 4.1: the same shape with a byteCount after every count, an asset block, precision
// timestamps. Returns the packet and the offsets of some byteCount fields.
struct Frame41 {
  std::vector<std::uint8_t> pkt;
  std::size_t body_count_at = 0, body_bytes_at = 0, asset_bytes_at = 0;
};
Frame41 frame_41() {
  Frame41 out;
  Bytes b;
  b.u16(7).u16(0);
  b.i32(2002);
  // marker sets: 1 set "a" (1 char + NUL = 2) + nMarkers 4 + 1 marker 12 = 18 bytes
  b.i32(1).i32(18).str("a").i32(1).f32(1).f32(2).f32(3);
  // unlabeled: 1 marker
  b.i32(1).i32(12).f32(7).f32(8).f32(9);
  // rigid bodies: 4 x 38 bytes
  out.body_count_at = b.size();
  b.i32(4);
  out.body_bytes_at = b.size();
  b.i32(4 * 38);
  body(b, 10, 1, 2, 3, 0, 0, 0, 1, 0.001f, 1);
  body(b, 11, 4, 5, 6, 0, 0, 1, 0, 0.002f, 1);
  body(b, 12, 7, 8, 9, 1, 0, 0, 0, 0.003f, 0);
  body(b, 13, -1, -2, -3, 0, 1, 0, 0, 0.004f, 1);
  // skeletons: none
  b.i32(0).i32(0);
  // assets: 1 asset of 20 opaque bytes (skipped by its byteCount)
  b.i32(1);
  out.asset_bytes_at = b.size();
  b.i32(20);
  for (int i = 0; i < 5; ++i) b.i32(-7);
  // labeled markers: 1 x 26
  b.i32(1).i32(26).i32((10 << 16) | 1).f32(1).f32(2).f32(3).f32(0.01f).i16(0).f32(0.0f);
  // force plates, devices: none
  b.i32(0).i32(0).i32(0).i32(0);
  b.u32(0)
      .u32(0)
      .f64(99.25)
      .u64(5000)
      .u64(5100)
      .u64(5300)
      .u32(1700000000)
      .u32(123)
      .i16(0x02)
      .i32(0);
  out.pkt = b.done();
  return out;
}

std::vector<std::uint8_t> capture_frame_30() {
  std::ifstream f(std::string(SKEIN_SHARED_DIR) + "/natnet-captures/mocapframe_packet_v3.bin",
                  std::ios::binary);
  if (!f) return {};
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

// Every strict prefix must be rejected: once with the header's nDataBytes left as it was
// (length_mismatch) and once with it patched to the prefix length (an inner bound must fire).
void check_every_truncation(const std::vector<std::uint8_t>& pkt, nn::Version v) {
  auto f = std::make_unique<nn::Frame>();
  for (std::size_t n = 0; n < pkt.size(); ++n) {
    std::vector<std::uint8_t> cut(pkt.begin(), pkt.begin() + static_cast<std::ptrdiff_t>(n));
    INFO("prefix of " << n << " bytes");
    nn::Error e = nn::decode_frame(cut, v, *f);
    REQUIRE(e);
    if (n >= 4) {
      CHECK(e.code == nn::Errc::length_mismatch);
      const auto nd = static_cast<std::uint16_t>(n - 4);
      std::memcpy(cut.data() + 2, &nd, 2);
      e = nn::decode_frame(cut, v, *f);
      REQUIRE(e);
      CHECK(e.offset <= n);
      CHECK(e.code != nn::Errc::length_mismatch);
    }
  }
  REQUIRE_FALSE(nn::decode_frame(pkt, v, *f));
}

}  // namespace

TEST_CASE("natnet decode: hand-built 4.0 frame with several bodies", "[natnet]") {
  const auto pkt = frame_40();
  auto f = std::make_unique<nn::Frame>();
  const nn::Error e = nn::decode_frame(pkt, {4, 0}, *f);
  INFO(e.message());
  REQUIRE_FALSE(e);
  CHECK(f->frame_number == 1001);
  CHECK(f->n_marker_sets == 1);
  CHECK(f->n_unlabeled == 0);
  REQUIRE(f->n_bodies == 3);
  CHECK(f->bodies[0].id == 1);
  CHECK(f->bodies[0].x == 0.5f);
  CHECK(f->bodies[0].z == -1.5f);
  CHECK(f->bodies[0].tracking_valid());
  CHECK(f->bodies[1].id == 4);
  CHECK(f->bodies[1].qw == 0.5f);
  CHECK(f->bodies[1].mean_error == 2e-4f);
  CHECK(f->bodies[2].id == 9);
  CHECK_FALSE(f->bodies[2].tracking_valid());
  CHECK(f->n_skeletons == 1);  // skeleton bones are not rigid bodies of the frame
  REQUIRE(f->n_labeled == 2);
  CHECK(f->labeled[0].model_id() == 1);
  CHECK(f->labeled[0].marker_id() == 3);
  CHECK(f->labeled[0].occluded());
  CHECK_FALSE(f->labeled[1].occluded());
  CHECK(f->labeled[1].residual == 0.002f);
  CHECK(f->n_force_plates == 1);
  CHECK(f->n_devices == 0);
  CHECK(f->timecode == 0x01020304u);
  CHECK(f->timecode_sub == 5u);
  CHECK(f->timestamp == 12.5);
  CHECK(f->mid_exposure == 1000u);
  CHECK(f->data_received == 1500u);
  CHECK(f->transmit == 2000u);
  CHECK(f->frame_params == 1);
  CHECK(f->system_latency_s(1000) == Approx(1.0));
  // Read as 4.1 the same bytes are garbage: the decoder must say so, not crash.
  CHECK(nn::decode_frame(pkt, {4, 1}, *f));
}

TEST_CASE("natnet decode: hand-built 4.1 frame with byte counts and an asset", "[natnet]") {
  const Frame41 t = frame_41();
  auto f = std::make_unique<nn::Frame>();
  const nn::Error e = nn::decode_frame(t.pkt, {4, 1}, *f);
  INFO(e.message());
  REQUIRE_FALSE(e);
  CHECK(f->frame_number == 2002);
  CHECK(f->n_marker_sets == 1);
  CHECK(f->n_unlabeled == 1);
  REQUIRE(f->n_bodies == 4);
  for (std::size_t i = 0; i < 4; ++i) CHECK(f->bodies[i].id == static_cast<int>(10 + i));
  CHECK(f->bodies[1].qz == 1.0f);
  CHECK_FALSE(f->bodies[2].tracking_valid());
  CHECK(f->bodies[3].y == -2.0f);
  CHECK(f->n_assets == 1);
  REQUIRE(f->n_labeled == 1);
  CHECK(f->labeled[0].model_id() == 10);
  CHECK(f->timestamp == 99.25);
  CHECK(f->transmit - f->mid_exposure == 300u);
  CHECK(f->precision_secs == 1700000000u);
  CHECK(f->precision_frac == 123u);
  CHECK(f->frame_params == 0x02);
  // Read as 4.0 (no byte counts) it does not parse.
  CHECK(nn::decode_frame(t.pkt, {4, 0}, *f));
}

TEST_CASE("natnet decode: 4.1 byteCount that disagrees is rejected", "[natnet]") {
  auto f = std::make_unique<nn::Frame>();
  Frame41 t = frame_41();
  std::int32_t wrong = 3 * 38;
  std::memcpy(t.pkt.data() + t.body_bytes_at, &wrong, 4);
  nn::Error e = nn::decode_frame(t.pkt, {4, 1}, *f);
  CHECK(e.code == nn::Errc::byte_count_mismatch);

  t = frame_41();
  std::int32_t huge = 60000;  // asset byteCount past the end
  std::memcpy(t.pkt.data() + t.asset_bytes_at, &huge, 4);
  e = nn::decode_frame(t.pkt, {4, 1}, *f);
  CHECK(e.code == nn::Errc::count_overrun);
  CHECK(e.offset == t.asset_bytes_at);

  t = frame_41();
  std::int32_t neg = -38;
  std::memcpy(t.pkt.data() + t.body_bytes_at, &neg, 4);
  e = nn::decode_frame(t.pkt, {4, 1}, *f);
  CHECK(e.code == nn::Errc::negative_count);
  CHECK(e.offset == t.body_bytes_at);
}

TEST_CASE("natnet decode: truncation at every offset errors, never crashes", "[natnet]") {
  check_every_truncation(frame_40(), {4, 0});
  check_every_truncation(frame_41().pkt, {4, 1});
  const auto real = capture_frame_30();
  if (real.empty()) {
    WARN("SKIPPED: natnet-captures absent; 3.0 capture truncation not run");
    return;
  }
  check_every_truncation(real, {3, 0});
}

TEST_CASE("natnet decode: negative and huge counts, wrong nDataBytes", "[natnet]") {
  auto f = std::make_unique<nn::Frame>();
  // frame_40 layout: header 4, frame 4, marker set count at 8, ... rigid body count at 42.
  const std::size_t body_count_at = 4 + 4 + 4 + (5 + 4 + 24) + 4;
  {
    Bytes b;
    b.b = frame_40();
    std::int32_t n;
    std::memcpy(&n, b.b.data() + body_count_at, 4);
    REQUIRE(n == 3);  // the hand-computed offset is right
    b.set_i32(body_count_at, -1);
    nn::Error e = nn::decode_frame(b.b, {4, 0}, *f);
    CHECK(e.code == nn::Errc::negative_count);
    CHECK(e.offset == body_count_at);
    CHECK(std::string(e.field) == "rigid body count");
    CHECK(e.message().find("rigid body count") != std::string::npos);

    b.set_i32(body_count_at, 0x7fffffff);
    e = nn::decode_frame(b.b, {4, 0}, *f);
    CHECK(e.code == nn::Errc::count_overrun);
    CHECK(e.offset == body_count_at);

    b.set_i32(8, -5);  // marker set count
    e = nn::decode_frame(b.b, {4, 0}, *f);
    CHECK(e.code == nn::Errc::negative_count);
    CHECK(e.offset == 8);
  }
  {
    auto p = frame_40();
    p[2] = static_cast<std::uint8_t>(p[2] + 1);  // nDataBytes one too many
    CHECK(nn::decode_frame(p, {4, 0}, *f).code == nn::Errc::length_mismatch);
    p = frame_40();
    p.push_back(0);  // a trailing byte the header does not count
    CHECK(nn::decode_frame(p, {4, 0}, *f).code == nn::Errc::length_mismatch);
    p = frame_40();
    p.push_back(0);  // counted, but after endOfData
    const auto nd = static_cast<std::uint16_t>(p.size() - 4);
    std::memcpy(p.data() + 2, &nd, 2);
    CHECK(nn::decode_frame(p, {4, 0}, *f).code == nn::Errc::trailing_bytes);
  }
  {
    auto p = frame_40();
    p[0] = 5;  // MODELDEF id on a frame
    CHECK(nn::decode_frame(p, {4, 0}, *f).code == nn::Errc::wrong_message);
    CHECK(nn::decode_frame(frame_40(), {2, 9}, *f).code == nn::Errc::unsupported_version);
    CHECK(nn::decode_frame(frame_40(), {5, 0}, *f).code == nn::Errc::unsupported_version);
  }
  {
    // A marker-set name without its NUL, running to the end of the packet.
    Bytes b;
    b.u16(7).u16(0).i32(1).i32(1).raw("abcdefgh", 8);
    const auto p = b.done();
    const nn::Error e = nn::decode_frame(p, {3, 0}, *f);
    CHECK(e.code == nn::Errc::unterminated_string);
    CHECK(e.offset == 12);
  }
}

TEST_CASE("natnet decode: random corruption of real and hand-built frames never crashes",
          "[natnet]") {
  std::vector<std::pair<std::vector<std::uint8_t>, nn::Version>> seeds = {{frame_40(), {4, 0}},
                                                                          {frame_41().pkt, {4, 1}}};
  const auto real = capture_frame_30();
  if (!real.empty()) seeds.push_back({real, {3, 0}});
  std::mt19937 rng(12345);
  auto f = std::make_unique<nn::Frame>();
  int errors = 0;
  for (const auto& [seed, v] : seeds) {
    for (int it = 0; it < 3000; ++it) {
      auto p = seed;
      const int flips = 1 + static_cast<int>(rng() % 4);
      for (int k = 0; k < flips; ++k)
        p[4 + rng() % (p.size() - 4)] = static_cast<std::uint8_t>(rng());
      const nn::Error e = nn::decode_frame(p, v, *f);
      if (e) {
        ++errors;
        CHECK(e.offset <= p.size());
      } else {
        CHECK(f->n_bodies <= nn::Frame::kMaxBodies);
      }
    }
  }
  CHECK(errors > 0);  // corruption is detected at least sometimes
}

TEST_CASE("natnet decode: hand-built 4.0 and 4.1 MODELDEF", "[natnet]") {
  // 4.0: a marker set, a rigid body with 2 markers (offsets, labels, names), a camera.
  Bytes b;
  b.u16(5).u16(0).i32(3);
  b.i32(0).str("ms").i32(2).str("m1").str("m2");
  b.i32(1).str("uav1").i32(21).i32(-1).f32(0.1f).f32(0.2f).f32(0.3f).i32(2);
  b.f32(1).f32(2).f32(3).f32(4).f32(5).f32(6).i32(1).i32(2).str("uav1_1").str("uav1_2");
  b.i32(5).str("cam0").f32(0).f32(0).f32(0).f32(0).f32(0).f32(0).f32(1);
  const auto p40 = b.done();
  nn::ModelDef md;
  nn::Error e = nn::decode_model_def(p40, {4, 0}, md);
  INFO(e.message());
  REQUIRE_FALSE(e);
  CHECK(md.n_datasets == 3);
  CHECK(md.marker_sets == std::vector<std::string>{"ms"});
  REQUIRE(md.rigid_bodies.size() == 1);
  CHECK(md.rigid_bodies[0].name == "uav1");
  CHECK(md.rigid_bodies[0].id == 21);
  CHECK(md.rigid_bodies[0].offset[2] == 0.3f);
  CHECK(md.rigid_bodies[0].n_markers == 2);
  // As 3.0 (no marker names) the same bytes do not parse cleanly.
  CHECK(nn::decode_model_def(p40, {3, 0}, md));

  // 4.1: every dataset has a sizeInBytes; an unknown type (6, asset) is skipped by it.
  Bytes c;
  c.u16(5).u16(0).i32(3);
  c.i32(1).i32(5 + 4 + 4 + 12 + 4).str("uav2").i32(22).i32(-1).f32(0).f32(0).f32(0).i32(0);
  c.i32(6).i32(12).i32(1).i32(2).i32(3);
  c.i32(1).i32(5 + 4 + 4 + 12 + 4).str("uav3").i32(23).i32(-1).f32(0).f32(0).f32(0).i32(0);
  auto p41 = c.done();
  e = nn::decode_model_def(p41, {4, 1}, md);
  INFO(e.message());
  REQUIRE_FALSE(e);
  REQUIRE(md.rigid_bodies.size() == 2);
  CHECK(md.rigid_bodies[0].name == "uav2");
  CHECK(md.rigid_bodies[1].name == "uav3");
  CHECK(md.rigid_bodies[1].id == 23);
  // A wrong sizeInBytes is an error.
  std::int32_t bad = 32;
  std::memcpy(p41.data() + 4 + 4 + 4, &bad, 4);
  CHECK(nn::decode_model_def(p41, {4, 1}, md).code == nn::Errc::byte_count_mismatch);
  // Unknown dataset type without sizes (4.0) cannot be skipped.
  Bytes d;
  d.u16(5).u16(0).i32(1).i32(9).i32(0);
  CHECK(nn::decode_model_def(d.done(), {4, 0}, md).code == nn::Errc::unknown_dataset);
  // Negative dataset count.
  Bytes g;
  g.u16(5).u16(0).i32(-2);
  CHECK(nn::decode_model_def(g.done(), {4, 0}, md).code == nn::Errc::negative_count);
}
