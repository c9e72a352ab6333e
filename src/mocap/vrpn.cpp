#include "skein/mocap/vrpn.hpp"

#include <arpa/inet.h>

#include <algorithm>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstring>

namespace skein::mocap::vrpn {

std::int32_t read_i32(const std::uint8_t* p) noexcept {
  const std::uint32_t u = (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) |
                          (std::uint32_t{p[2]} << 8) | std::uint32_t{p[3]};
  return static_cast<std::int32_t>(u);
}

double read_f64(const std::uint8_t* p) noexcept {
  std::uint64_t u = 0;
  for (int i = 0; i < 8; ++i) u = (u << 8) | p[i];
  return std::bit_cast<double>(u);
}

void write_i32(std::uint8_t* p, std::int32_t v) noexcept {
  const auto u = static_cast<std::uint32_t>(v);
  p[0] = static_cast<std::uint8_t>(u >> 24);
  p[1] = static_cast<std::uint8_t>(u >> 16);
  p[2] = static_cast<std::uint8_t>(u >> 8);
  p[3] = static_cast<std::uint8_t>(u);
}

void write_f64(std::uint8_t* p, double v) noexcept {
  std::uint64_t u = std::bit_cast<std::uint64_t>(v);
  for (int i = 7; i >= 0; --i) {
    p[i] = static_cast<std::uint8_t>(u);
    u >>= 8;
  }
}

std::array<std::uint8_t, kCookieSize> make_cookie() noexcept {
  std::array<std::uint8_t, kCookieSize> c{};
  constexpr std::string_view text = "vrpn: ver. 07.35  0";
  std::memcpy(c.data(), text.data(), text.size());
  return c;
}

std::string check_cookie(std::span<const std::uint8_t> cookie) {
  if (cookie.size() < kCookieSize)
    return "cookie too short (" + std::to_string(cookie.size()) + " bytes)";
  constexpr std::string_view prefix = "vrpn: ver. ";
  const std::string_view got(reinterpret_cast<const char*>(cookie.data()), kCookieSize);
  if (got.substr(0, prefix.size()) != prefix) return "not a VRPN cookie";
  const std::string_view major = got.substr(prefix.size(), 2);
  if (major != "07") return "VRPN major version " + std::string(major) + " is not 07";
  return {};
}

Parse parse_message(std::span<const std::uint8_t> stream, Message& out, std::string_view& error) {
  if (stream.size() < kHeaderSize) return Parse::need_more;
  const std::int32_t length = read_i32(stream.data());
  if (length < static_cast<std::int32_t>(kHeaderSize)) {
    error = "message length shorter than its header";
    return Parse::error;
  }
  const auto body_len = static_cast<std::size_t>(length) - kHeaderSize;
  if (body_len > kMaxBody) {
    error = "message body larger than 64 KiB";
    return Parse::error;
  }
  const std::size_t total = kHeaderSize + padded(body_len);
  if (stream.size() < total) return Parse::need_more;
  const std::uint8_t* p = stream.data();
  out.header = Header{length,           read_i32(p + 4),  read_i32(p + 8),
                      read_i32(p + 12), read_i32(p + 16), read_i32(p + 20)};
  out.body = stream.subspan(kHeaderSize, body_len);
  out.consumed = total;
  return Parse::ok;
}

bool parse_description(std::span<const std::uint8_t> body, std::string_view& name,
                       std::string_view& error) {
  if (body.size() < 4) {
    error = "description shorter than its length field";
    return false;
  }
  const std::int32_t len = read_i32(body.data());
  if (len < 0 || static_cast<std::size_t>(len) > body.size() - 4) {
    error = "description name length out of range";
    return false;
  }
  std::string_view s(reinterpret_cast<const char*>(body.data() + 4), static_cast<std::size_t>(len));
  const auto nul = s.find('\0');
  if (nul != std::string_view::npos) s = s.substr(0, nul);
  if (s.empty()) {
    error = "description with an empty name";
    return false;
  }
  name = s;
  return true;
}

bool parse_pos_quat(std::span<const std::uint8_t> body, PosQuat& out, std::string_view& error) {
  if (body.size() < kPosQuatBodySize) {
    error = "Pos_Quat body shorter than 64 bytes";
    return false;
  }
  const std::uint8_t* p = body.data();
  out.sensor = read_i32(p);
  for (int i = 0; i < 3; ++i) out.pos[i] = read_f64(p + 8 + 8 * i);
  for (int i = 0; i < 4; ++i) out.quat[i] = read_f64(p + 32 + 8 * i);
  for (double v : out.pos)
    if (!std::isfinite(v)) {
      error = "Pos_Quat position not finite";
      return false;
    }
  double n2 = 0;
  for (double v : out.quat) {
    if (!std::isfinite(v)) {
      error = "Pos_Quat quaternion not finite";
      return false;
    }
    n2 += v * v;
  }
  if (n2 < 1e-6) {
    error = "Pos_Quat quaternion of zero length";
    return false;
  }
  return true;
}

std::vector<std::uint8_t> encode_message(std::int32_t sender, std::int32_t type, std::int32_t sec,
                                         std::int32_t usec, std::int32_t seq,
                                         std::span<const std::uint8_t> body) {
  std::vector<std::uint8_t> m(kHeaderSize + padded(body.size()), 0);
  write_i32(&m[0], static_cast<std::int32_t>(kHeaderSize + body.size()));
  write_i32(&m[4], sec);
  write_i32(&m[8], usec);
  write_i32(&m[12], sender);
  write_i32(&m[16], type);
  write_i32(&m[20], seq);
  if (!body.empty()) std::memcpy(&m[kHeaderSize], body.data(), body.size());
  return m;
}

std::vector<std::uint8_t> encode_description(std::int32_t type, std::int32_t id,
                                             const std::string& name, std::int32_t sec,
                                             std::int32_t usec, std::int32_t seq) {
  std::vector<std::uint8_t> body(4 + name.size() + 1, 0);
  write_i32(body.data(), static_cast<std::int32_t>(name.size() + 1));
  std::memcpy(body.data() + 4, name.data(), name.size());
  return encode_message(id, type, sec, usec, seq, body);
}

std::vector<std::uint8_t> encode_udp_description(const std::string& host, int port,
                                                 std::int32_t sec, std::int32_t usec,
                                                 std::int32_t seq) {
  std::vector<std::uint8_t> body(host.begin(), host.end());
  body.push_back(0);
  return encode_message(port, kUdpDescription, sec, usec, seq, body);
}

bool parse_udp_description(std::span<const std::uint8_t> body, std::string_view& host,
                           std::string_view& error) {
  std::string_view s(reinterpret_cast<const char*>(body.data()), body.size());
  const auto nul = s.find('\0');
  if (nul == std::string_view::npos) {
    error = "UDP description without its terminating NUL";
    return false;
  }
  s = s.substr(0, nul);
  if (s.empty()) {
    error = "UDP description with an empty host";
    return false;
  }
  host = s;
  return true;
}

std::vector<std::uint8_t> encode_udp_request(const std::string& ip, int port) {
  const std::string text = ip + " " + std::to_string(port);
  std::vector<std::uint8_t> d(text.begin(), text.end());
  d.push_back(0);
  return d;
}

bool parse_udp_request(std::span<const std::uint8_t> datagram, std::string& host, int& port,
                       std::string& error) {
  if (datagram.empty()) {
    error = "empty connection request";
    return false;
  }
  // The library reads at most 199 bytes and forces a NUL after them; the text ends at the NUL.
  std::string_view s(reinterpret_cast<const char*>(datagram.data()),
                     std::min(datagram.size(), kMaxUdpRequest));
  if (const auto nul = s.find('\0'); nul != std::string_view::npos) s = s.substr(0, nul);
  // sscanf("%s %d"): skip white space, a word, white space, a decimal integer.
  auto is_space = [](char c) { return std::isspace(static_cast<unsigned char>(c)) != 0; };
  std::size_t i = 0;
  while (i < s.size() && is_space(s[i])) ++i;
  const std::size_t h0 = i;
  while (i < s.size() && !is_space(s[i])) ++i;
  const std::string_view h = s.substr(h0, i - h0);
  while (i < s.size() && is_space(s[i])) ++i;
  std::size_t p0 = i;
  if (i < s.size() && (s[i] == '-' || s[i] == '+')) ++i;
  const std::size_t digits0 = i;
  while (i < s.size() && i - digits0 < 9 && std::isdigit(static_cast<unsigned char>(s[i]))) ++i;
  if (h.empty() || i == digits0) {
    error = "malformed connection request (want \"<host> <port>\")";
    return false;
  }
  const long v = std::stol(std::string(s.substr(p0, i - p0)));
  if (v < 1024 || v > 65535) {
    error = "connection request port " + std::to_string(v) + " outside 1024..65535";
    return false;
  }
  for (char c : h)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.') {
      error = "connection request host has a character other than letters, digits and dots";
      return false;
    }
  in_addr a{};
  const std::string hs(h);
  if (inet_pton(AF_INET, hs.c_str(), &a) != 1) {
    error = "connection request host '" + hs + "' is not an IPv4 address (no name lookups)";
    return false;
  }
  host = hs;
  port = static_cast<int>(v);
  return true;
}

}  // namespace skein::mocap::vrpn
