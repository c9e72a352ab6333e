// Fuzz target: the VRPN stream framing and message bodies (mocap/vrpn.hpp), fed the way the
// TCP client receives them: in arbitrary chunks. Input: byte 0 seeds the chunk sizes, the rest
// is the stream from the server (cookie first). The stream is framed twice, whole and chunk by
// chunk through a growing buffer as the client does (append, frame while complete, drop what
// was consumed); both must yield the same messages and the same verdict. Every body is also
// parsed as a description and as a Pos_Quat. Properties: framing never reads past what has
// arrived, consumed is a padded multiple of 8, rejected input names its reason, accepted
// Pos_Quats are finite with a non-zero quaternion, description names are non-empty and NUL-free.
// The bytes are also framed as one UDP datagram and parsed as a UDP connection request.
#include <cctype>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <string_view>
#include <vector>

#include "skein/mocap/vrpn.hpp"
#include "tests/fuzz/check.hpp"

namespace vrpn = skein::mocap::vrpn;

namespace {

struct Seen {
  vrpn::Header header;
  std::vector<std::uint8_t> body;
  bool operator==(const Seen& o) const {
    return std::memcmp(&header, &o.header, sizeof header) == 0 && body == o.body;
  }
};

struct Outcome {
  bool cookie_ok = false;
  bool framing_error = false;
  std::vector<Seen> messages;
};

void check_bodies(const vrpn::Message& m) {
  std::string_view err;
  std::string_view name;
  if (vrpn::parse_description(m.body, name, err)) {
    FUZZ_CHECK(!name.empty() && name.find('\0') == std::string_view::npos);
    FUZZ_CHECK(name.data() >= reinterpret_cast<const char*>(m.body.data()) + 4);
    FUZZ_CHECK(name.data() + name.size() <=
               reinterpret_cast<const char*>(m.body.data() + m.body.size()));
  } else {
    FUZZ_CHECK(!err.empty());
  }
  err = {};
  std::string_view host;
  if (vrpn::parse_udp_description(m.body, host, err)) {
    FUZZ_CHECK(!host.empty() && host.find('\0') == std::string_view::npos);
    FUZZ_CHECK(host.data() + host.size() <
               reinterpret_cast<const char*>(m.body.data() + m.body.size()));  // its NUL is inside
  } else {
    FUZZ_CHECK(!err.empty());
  }
  err = {};
  vrpn::PosQuat pq;
  if (vrpn::parse_pos_quat(m.body, pq, err)) {
    double n2 = 0;
    for (double v : pq.pos) FUZZ_CHECK(std::isfinite(v));
    for (double v : pq.quat) {
      FUZZ_CHECK(std::isfinite(v));
      n2 += v * v;
    }
    FUZZ_CHECK(n2 > 0);
  } else {
    FUZZ_CHECK(!err.empty());
  }
}

// Frames every complete message at the start of `buf`; returns the bytes consumed.
std::size_t frame_all(std::span<const std::uint8_t> buf, Outcome& out) {
  std::size_t off = 0;
  while (!out.framing_error) {
    vrpn::Message m;
    std::string_view err;
    const auto st = vrpn::parse_message(buf.subspan(off), m, err);
    if (st == vrpn::Parse::need_more) break;
    if (st == vrpn::Parse::error) {
      FUZZ_CHECK(!err.empty());
      out.framing_error = true;
      break;
    }
    FUZZ_CHECK(m.consumed >= vrpn::kHeaderSize && m.consumed % vrpn::kAlign == 0);
    FUZZ_CHECK(m.consumed <= buf.size() - off);
    FUZZ_CHECK(m.header.length >= static_cast<std::int32_t>(vrpn::kHeaderSize));
    FUZZ_CHECK(m.body.size() == static_cast<std::size_t>(m.header.length) - vrpn::kHeaderSize);
    FUZZ_CHECK(m.body.size() <= vrpn::kMaxBody);
    FUZZ_CHECK(m.body.data() == buf.data() + off + vrpn::kHeaderSize);
    check_bodies(m);
    out.messages.push_back({m.header, {m.body.begin(), m.body.end()}});
    off += m.consumed;
  }
  return off;
}

Outcome whole(std::span<const std::uint8_t> stream) {
  Outcome out;
  if (stream.size() < vrpn::kCookieSize) return out;
  if (!vrpn::check_cookie(stream.first(vrpn::kCookieSize)).empty()) return out;
  out.cookie_ok = true;
  frame_all(stream.subspan(vrpn::kCookieSize), out);
  return out;
}

Outcome chunked(std::span<const std::uint8_t> stream, std::uint32_t seed) {
  Outcome out;
  std::vector<std::uint8_t> buf;
  bool cookie_checked = false;
  std::size_t pos = 0;
  while (pos < stream.size() && !out.framing_error) {
    seed = seed * 1103515245u + 12345u;  // chunk sizes 1..64 (small, to split every field)
    const std::size_t n = std::min<std::size_t>(1 + (seed >> 16) % 64, stream.size() - pos);
    buf.insert(buf.end(), stream.begin() + static_cast<std::ptrdiff_t>(pos),
               stream.begin() + static_cast<std::ptrdiff_t>(pos + n));
    pos += n;
    std::size_t off = 0;
    if (!cookie_checked) {
      if (buf.size() < vrpn::kCookieSize) continue;
      const std::string why = vrpn::check_cookie({buf.data(), vrpn::kCookieSize});
      if (!why.empty()) return out;
      cookie_checked = out.cookie_ok = true;
      off = vrpn::kCookieSize;
    }
    // The stored bodies are copies, so the views into `buf` may die when it is compacted.
    off += frame_all(std::span<const std::uint8_t>(buf).subspan(off), out);
    buf.erase(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(off));
  }
  return out;
}

// The stream read as a UDP connection request ("<ip> <port>\0"): accepted ones hold what the
// library's server accepts, and encode back to a request that parses the same.
void check_request(std::span<const std::uint8_t> datagram) {
  std::string host, err;
  int port = 0;
  if (!vrpn::parse_udp_request(datagram, host, port, err)) {
    FUZZ_CHECK(!err.empty());
    return;
  }
  FUZZ_CHECK(port >= 1024 && port <= 65535);
  FUZZ_CHECK(!host.empty() && host.size() <= vrpn::kMaxUdpRequest);
  for (char c : host) FUZZ_CHECK(std::isalnum(static_cast<unsigned char>(c)) || c == '.');
  std::string host2, err2;
  int port2 = 0;
  FUZZ_CHECK(vrpn::parse_udp_request(vrpn::encode_udp_request(host, port), host2, port2, err2));
  FUZZ_CHECK(host2 == host && port2 == port);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::span<const std::uint8_t> stream(data + 1, size - 1);
  if (stream.size() >= vrpn::kCookieSize) {
    const std::string why = vrpn::check_cookie(stream.first(vrpn::kCookieSize));
    FUZZ_CHECK(why.empty() == (std::memcmp(stream.data(), "vrpn: ver. 07", 13) == 0));
  } else {
    FUZZ_CHECK(!vrpn::check_cookie(stream).empty());
  }
  const Outcome a = whole(stream);
  const Outcome b = chunked(stream, data[0]);
  FUZZ_CHECK(a.cookie_ok == b.cookie_ok);
  FUZZ_CHECK(a.framing_error == b.framing_error);
  FUZZ_CHECK(a.messages == b.messages);
  // The same bytes as one UDP datagram of messages (no cookie: the server's UDP path), and as a
  // connection request.
  Outcome datagram;
  frame_all(stream, datagram);
  check_request(stream);
  return 0;
}
