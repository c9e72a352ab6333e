// VRPN wire format (TCP), the subset a tracker client needs: the cookie, the message framing,
// sender/type descriptions and `vrpn_Tracker Pos_Quat`. Pure: bytes in, structs out; no sockets.
// Facts: ../shared/reference/mocap-protocols.md. Everything is big-endian.
//
//   cookie   : 24 bytes, "vrpn: ver. 07.35  0" NUL-padded; only the major version must match.
//   message  : header  int32 length, sec, usec, sender, type, sequence   (24 bytes, 8-aligned)
//              body    `length - 24` bytes, then padding to a multiple of 8
//              (length = padded header + UNPADDED body, as the library's code does)
//   sender/type description (type -1 / -2): body int32 len, then the NUL-terminated name; the
//              id being described is the header's `sender` field.
//   Pos_Quat : body int32 sensor, int32 pad, float64 pos[3], float64 quat[4] (x, y, z, w).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace skein::mocap::vrpn {

inline constexpr std::size_t kCookieSize = 24;
inline constexpr std::size_t kHeaderSize = 24;
inline constexpr std::size_t kAlign = 8;
inline constexpr std::string_view kMagic = "vrpn: ver. 07.35";
inline constexpr std::string_view kPosQuatType = "vrpn_Tracker Pos_Quat";
inline constexpr std::size_t kPosQuatBodySize = 64;
/// Largest message body accepted; anything bigger is a framing error (real ones are < 2 KiB).
inline constexpr std::size_t kMaxBody = 64 * 1024;

// System message types (negative ids).
inline constexpr std::int32_t kSenderDescription = -1;
inline constexpr std::int32_t kTypeDescription = -2;
inline constexpr std::int32_t kUdpDescription = -3;
inline constexpr std::int32_t kLogDescription = -4;
inline constexpr std::int32_t kDisconnectMessage = -5;

/// Our own cookie: kMagic, two spaces, remote-log mode '0', NUL padding to 24 bytes.
std::array<std::uint8_t, kCookieSize> make_cookie() noexcept;

/// Checks a peer's cookie. Returns "" if acceptable (major version 07), else why not.
std::string check_cookie(std::span<const std::uint8_t> cookie);

struct Header {
  std::int32_t length = 0;  // padded header + unpadded body
  std::int32_t sec = 0;
  std::int32_t usec = 0;
  std::int32_t sender = 0;
  std::int32_t type = 0;
  std::int32_t sequence = 0;
};

struct Message {
  Header header;
  std::span<const std::uint8_t> body;  // unpadded, points into the caller's buffer
  std::size_t consumed = 0;            // bytes of the stream this message takes (with padding)
};

enum class Parse { ok, need_more, error };

/// Frames one message from the start of `stream`. need_more: not all of it has arrived yet.
/// error: `error` says what is wrong (bad length). Cheap, never allocates.
Parse parse_message(std::span<const std::uint8_t> stream, Message& out, std::string_view& error);

/// The name in a sender/type description body; false (and `error`) if malformed.
bool parse_description(std::span<const std::uint8_t> body, std::string_view& name,
                       std::string_view& error);

struct PosQuat {
  std::int32_t sensor = 0;
  double pos[3] = {0, 0, 0};
  double quat[4] = {0, 0, 0, 1};  // x, y, z, w
};

/// A Pos_Quat body; false (and `error`) if malformed or non-finite. Cheap, never allocates.
bool parse_pos_quat(std::span<const std::uint8_t> body, PosQuat& out, std::string_view& error);

/// Rounds n up to the 8-byte alignment.
constexpr std::size_t padded(std::size_t n) noexcept { return (n + kAlign - 1) / kAlign * kAlign; }

// ---- big-endian primitives (shared by the client's decoder and the sim's encoder) ----------
std::int32_t read_i32(const std::uint8_t* p) noexcept;
double read_f64(const std::uint8_t* p) noexcept;
void write_i32(std::uint8_t* p, std::int32_t v) noexcept;
void write_f64(std::uint8_t* p, double v) noexcept;

}  // namespace skein::mocap::vrpn
