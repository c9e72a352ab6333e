// PoseBuffer / Seqlock / SpscRing: no torn snapshot ever, monotonic per reader, layout, and an
// SPSC stress where every item arrives exactly once, in order. Loops are bounded by counts, not
// by time; these run under TSan (label threaded).
#include <atomic>
#include <catch2/catch.hpp>
#include <cstdint>
#include <thread>
#include <vector>

#include "skein/mocap/pose_buffer.hpp"
#include "skein/rt/seqlock.hpp"
#include "skein/rt/spsc_ring.hpp"

using skein::mocap::BodySample;
using skein::mocap::PoseBuffer;

namespace {

// Every field derived from one counter n: a torn read mixes two n's and fails the check.
BodySample sample_of(std::uint32_t n) {
  BodySample s;
  const double d = n;
  s.x = d;
  s.y = 2 * d;
  s.z = 3 * d;
  s.qx = -d;
  s.qy = d + 0.5;
  s.qz = d * 0.25;
  s.qw = d + 1;
  s.capture_ns = static_cast<std::int64_t>(n) * 7;
  s.receive_ns = static_cast<std::int64_t>(n) * 11;
  s.frame = n;
  s.valid = (n % 2) == 0;
  return s;
}

bool consistent(const BodySample& s) {
  const std::uint32_t n = s.frame;
  const BodySample e = sample_of(n);
  if (n == 0) return s.x == 0 && s.frame == 0;  // never written: the default sample
  return s.x == e.x && s.y == e.y && s.z == e.z && s.qx == e.qx && s.qy == e.qy && s.qz == e.qz &&
         s.qw == e.qw && s.capture_ns == e.capture_ns && s.receive_ns == e.receive_ns &&
         s.valid == e.valid;
}

}  // namespace

TEST_CASE("pose buffer: 1 writer, 3 readers, no torn or backwards snapshot", "[rt][pose]") {
  constexpr std::uint32_t kWrites = 500000;
  constexpr int kReadsPerReader = 1000000;
  PoseBuffer buf(2);
  std::atomic<bool> go{false};
  std::atomic<int> torn{0}, backwards{0};
  std::thread writer([&] {
    while (!go.load()) {
    }
    for (std::uint32_t n = 1; n <= kWrites; ++n) {
      buf.write(0, sample_of(n));
      buf.write(1, sample_of(n));
    }
  });
  std::vector<std::thread> readers;
  for (int r = 0; r < 3; ++r) {
    readers.emplace_back([&] {
      while (!go.load()) {
      }
      std::uint32_t last = 0;
      for (int i = 0; i < kReadsPerReader; ++i) {
        const BodySample s = buf.read(static_cast<std::size_t>(i % 2 == 0 ? 0 : 1));
        if (!consistent(s)) torn.fetch_add(1);
        if (i % 2 == 0) {  // slot 0 only: per-slot monotonic
          if (s.frame < last) backwards.fetch_add(1);
          last = s.frame;
        }
      }
    });
  }
  go.store(true);
  writer.join();
  for (auto& t : readers) t.join();
  CHECK(torn.load() == 0);
  CHECK(backwards.load() == 0);
  CHECK(buf.read(0).frame == kWrites);
  CHECK(buf.version(0) == kWrites);
  CHECK(consistent(buf.read(1)));
  CHECK(buf.read(5).frame == 0);  // out of range: default, invalid
  CHECK_FALSE(buf.read(5).valid);
  buf.write(5, sample_of(3));  // ignored
  CHECK(buf.version(5) == 0);
}

TEST_CASE("seqlock: payload larger than 8 bytes, alignment and padding", "[rt][seqlock]") {
  static_assert(sizeof(BodySample) > 8);
  CHECK(alignof(skein::rt::Seqlock<BodySample>) == 128);
  CHECK(sizeof(skein::rt::Seqlock<BodySample>) % 128 == 0);
  skein::rt::Seqlock<BodySample> slots[2];
  const auto a = reinterpret_cast<std::uintptr_t>(&slots[0]);
  const auto b = reinterpret_cast<std::uintptr_t>(&slots[1]);
  CHECK(a % 128 == 0);
  CHECK(b - a == sizeof(skein::rt::Seqlock<BodySample>));
  CHECK(b - a >= 128);

  struct Big {
    std::uint64_t w[9];
  };
  skein::rt::Seqlock<Big> s;
  Big v{};
  for (int i = 0; i < 9; ++i) v.w[i] = 100 + static_cast<std::uint64_t>(i);
  s.store(v);
  Big out{};
  REQUIRE(s.try_load(out));
  for (int i = 0; i < 9; ++i) CHECK(out.w[i] == 100 + static_cast<std::uint64_t>(i));
  CHECK(s.version() == 1);
  skein::rt::Seqlock<Big> t(v);
  CHECK(t.load().w[8] == 108);

  // 3-byte payload (not a multiple of a word) round-trips too.
  struct Tiny {
    char c[3];
  };
  skein::rt::Seqlock<Tiny> u;
  u.store(Tiny{{'a', 'b', 'c'}});
  CHECK(u.load().c[2] == 'c');
}

TEST_CASE("spsc ring: push, pop, full, empty", "[rt][spsc]") {
  skein::rt::SpscRing<int> r(3);  // rounded up to 4
  CHECK(r.capacity() == 4);
  int out = -1;
  CHECK_FALSE(r.pop(out));
  CHECK(r.size() == 0);
  for (int i = 0; i < 4; ++i) CHECK(r.push(i));
  CHECK_FALSE(r.push(99));  // full: refused
  CHECK(r.size() == 4);
  for (int i = 0; i < 4; ++i) {
    REQUIRE(r.pop(out));
    CHECK(out == i);
  }
  CHECK_FALSE(r.pop(out));
  // Wrap around several times.
  for (int i = 0; i < 10; ++i) {
    CHECK(r.push(i));
    REQUIRE(r.pop(out));
    CHECK(out == i);
  }
  CHECK(r.size() == 0);
}

TEST_CASE("spsc ring: 2-thread stress, every item exactly once in order", "[rt][spsc]") {
  constexpr std::uint64_t kItems = 500000;
  skein::rt::SpscRing<std::uint64_t> r(64);
  std::atomic<std::uint64_t> refused{0};
  std::thread producer([&] {
    for (std::uint64_t i = 1; i <= kItems;) {
      if (r.push(i)) {
        ++i;
      } else {
        refused.fetch_add(1, std::memory_order_relaxed);
        std::this_thread::yield();
      }
    }
  });
  std::uint64_t expected = 1, out_of_order = 0;
  while (expected <= kItems) {
    std::uint64_t v = 0;
    if (!r.pop(v)) {
      std::this_thread::yield();
      continue;
    }
    if (v != expected) ++out_of_order;
    expected = v + 1;
  }
  producer.join();
  std::uint64_t extra = 0;
  CHECK_FALSE(r.pop(extra));
  CHECK(out_of_order == 0);
  CHECK(expected == kItems + 1);
}
