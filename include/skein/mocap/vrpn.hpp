// VRPN wire format, the subset a tracker client and server need: the cookie, the message framing
// (the same on TCP and in UDP datagrams), sender/type/UDP descriptions, `vrpn_Tracker Pos_Quat`,
// pings and pongs, and the UDP connection request. Pure: bytes in, structs out; no sockets.
// Facts: ../shared/reference/mocap-protocols.md. Everything is big-endian.
//
//   cookie   : 24 bytes, "vrpn: ver. 07.35  0" NUL-padded; only the major version must match.
//   message  : header  int32 length, sec, usec, sender, type, sequence   (24 bytes, 8-aligned)
//              body    `length - 24` bytes, then padding to a multiple of 8
//              (length = padded header + UNPADDED body, as the library's code does)
//   sender/type description (type -1 / -2): body int32 len, then the NUL-terminated name; the
//              id being described is the header's `sender` field.
//   Pos_Quat : body int32 sensor, int32 pad, float64 pos[3], float64 quat[4] (x, y, z, w).
//
// Facts below from the VRPN library's source (github.com/vrpn/vrpn, vrpn_Connection.C and
// vrpn_BaseClass.C), read for this code:
//   UDP connection request (vrpn_udp_request_lob_packet): a `name@host` client (no "tcp://")
//     opens a TCP listener of its own and sends, to the server's UDP port (3883), one datagram
//     sprintf("%s %d", its_ip, tcp_port) with the terminating NUL ("10.0.0.5 40123\0"); it
//     repeats it every 2 s until called back. The server (server_check_for_incoming_connections)
//     reads <= 199 bytes, requires sscanf("%s %d") == 2, port >= 1024 and a host of letters,
//     digits and dots only (else "Malformed request" / "Bad port" / "Bad hostname", ignored), then
//     connects TCP to the host:port IN the request and flushes further queued requests.
//   Cookies: each side writes its cookie as soon as the TCP connection exists
//   (setup_new_connection)
//     and sends nothing else before it has read the peer's cookie (finish_new_connection_setup).
//   After the peer's cookie each side packs, in this order: a log description (only if remote
//     logging was asked), a UDP_DESCRIPTION (-3) unless the endpoint is TCP-only, its sender
//     descriptions, its type descriptions. A connection the server ACCEPTED on TCP (the
//     `tcp://` path) and a client that connected with `tcp://` are TCP-only.
//   UDP_DESCRIPTION: header sender = the UDP port to send to, body = that host's IP as a
//     NUL-terminated string; sent reliably (TCP). The receiver connects a UDP socket there
//     (handle_UDP_message); from then on every message packed vrpn_CONNECTION_LOW_LATENCY goes
//     in UDP datagrams, several messages per datagram, each framed as on TCP. Trackers pack their
//     reports LOW_LATENCY (vrpn_Tracker*.C), so on the call-back path poses go over UDP by
//     default; descriptions, pings and pongs are RELIABLE and stay on TCP.
//   Pings: the CLIENT pings (vrpn_BaseClassUnique::client_mainloop): type
//     "vrpn_Base ping_message", empty body, sender = the device (tracker) name, reliable; once at
//     start and after a dropped connection, then once a second while no pong has come. Warnings
//     "No response from server for >= 3 seconds" every second from 3 s, and from 10 s
//     "No response from server for >= 10 seconds" (flatlined) until a pong:
//     "Server connection re-established!". The SERVER answers each ping of a device it serves
//     (handle_ping, registered for that device's sender) with "vrpn_Base pong_message", empty
//     body, sender = the device, reliable. A server never pings.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace skein::mocap::vrpn {

inline constexpr std::size_t kCookieSize = 24;
inline constexpr std::size_t kHeaderSize = 24;
inline constexpr std::size_t kAlign = 8;
inline constexpr std::string_view kMagic = "vrpn: ver. 07.35";
inline constexpr std::string_view kPosQuatType = "vrpn_Tracker Pos_Quat";
inline constexpr std::string_view kPingType = "vrpn_Base ping_message";
inline constexpr std::string_view kPongType = "vrpn_Base pong_message";
/// The server's default port (TCP and UDP), vrpn_DEFAULT_LISTEN_PORT_NO.
inline constexpr int kDefaultPort = 3883;
/// A connection request is read into 200 bytes, NUL-forced at the last (vrpn_Connection.C).
inline constexpr std::size_t kMaxUdpRequest = 199;
/// The library's seconds without a pong before a client warns (then 10 s: flatlined).
inline constexpr double kPongWarnS = 3.0;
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

/// A UDP connection request ("<host> <port>\0"): the host (IPv4 dotted quad: we resolve no names)
/// and the TCP port to call back. False (and `error`, which names the problem) when the library's
/// server would ignore it, or when the host is a name rather than an address.
bool parse_udp_request(std::span<const std::uint8_t> datagram, std::string& host, int& port,
                       std::string& error);
/// The request a client sends: "<ip> <port>" and the NUL.
std::vector<std::uint8_t> encode_udp_request(const std::string& ip, int port);

/// A UDP_DESCRIPTION body: the NUL-terminated host address; the port is the header's sender.
bool parse_udp_description(std::span<const std::uint8_t> body, std::string_view& host,
                           std::string_view& error);

/// One framed message (header + body + padding), as marshall_message lays it out.
std::vector<std::uint8_t> encode_message(std::int32_t sender, std::int32_t type, std::int32_t sec,
                                         std::int32_t usec, std::int32_t seq,
                                         std::span<const std::uint8_t> body);
/// A sender (type -1) or type (type -2) description of `id` named `name`.
std::vector<std::uint8_t> encode_description(std::int32_t type, std::int32_t id,
                                             const std::string& name, std::int32_t sec,
                                             std::int32_t usec, std::int32_t seq);
/// A UDP_DESCRIPTION: "send your UDP to host:port".
std::vector<std::uint8_t> encode_udp_description(const std::string& host, int port,
                                                 std::int32_t sec, std::int32_t usec,
                                                 std::int32_t seq);

/// Rounds n up to the 8-byte alignment.
constexpr std::size_t padded(std::size_t n) noexcept {
  return (n + kAlign - 1) / kAlign * kAlign;
}

// ---- big-endian primitives (shared by the client's decoder and the sim's encoder) ----------
std::int32_t read_i32(const std::uint8_t* p) noexcept;
double read_f64(const std::uint8_t* p) noexcept;
void write_i32(std::uint8_t* p, std::int32_t v) noexcept;
void write_f64(std::uint8_t* p, double v) noexcept;

}  // namespace skein::mocap::vrpn
