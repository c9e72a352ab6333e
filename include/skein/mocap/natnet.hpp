// NatNet (OptiTrack Motive) wire decoder: datagram bytes -> plain structs. Pure: no sockets,
// clocks or logging. Facts: shared/reference/mocap-protocols.md (NatNet section).
// Supported stream versions: 3.0, 3.1, 4.0, 4.1 (4.1+: a byteCount after every frame count and a
// sizeInBytes per model dataset). Every count and length from the wire is bound-checked; bad
// input yields an Error naming the field and the byte offset, never an out-of-bounds read.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "skein/core/limits.hpp"

namespace skein::mocap::natnet {

// Message ids (uint16 at offset 0 of every packet).
inline constexpr std::uint16_t kConnect = 0;
inline constexpr std::uint16_t kServerInfo = 1;
inline constexpr std::uint16_t kRequest = 2;
inline constexpr std::uint16_t kResponse = 3;
inline constexpr std::uint16_t kRequestModelDef = 4;
inline constexpr std::uint16_t kModelDef = 5;
inline constexpr std::uint16_t kRequestFrameOfData = 6;
inline constexpr std::uint16_t kFrameOfData = 7;
inline constexpr std::uint16_t kMessageString = 8;
inline constexpr std::uint16_t kDisconnect = 9;
inline constexpr std::uint16_t kKeepAlive = 10;
inline constexpr std::uint16_t kDisconnectByTimeout = 11;
inline constexpr std::uint16_t kEchoRequest = 12;
inline constexpr std::uint16_t kEchoResponse = 13;
inline constexpr std::uint16_t kDiscovery = 14;
inline constexpr std::uint16_t kUnrecognizedRequest = 100;

inline constexpr std::size_t kMaxPacket = 65503;
inline constexpr std::size_t kServerInfoPayload = 279;        // NatNet 3.0+
inline constexpr std::size_t kServerInfoLegacyPayload = 264;  // before 3.0
inline constexpr std::size_t kRigidBodyBytes = 38;            // one 3.0+ rigid body in a frame
/// CONNECT's sender record: char name[256], uint8 appVersion[4], uint8 natnetVersion[4] (the
/// NatNetLib 3.0 capture connect_packet_v3.bin: 268 bytes, nDataBytes 264).
inline constexpr std::size_t kSenderNameBytes = 256;
inline constexpr std::size_t kConnectPayload = kSenderNameBytes + 4 + 4;
/// frameParams bits (NaturalPoint's NatNetClient.py, NatNet SDK 4.x: `is_recording = param &
/// 0x01`, `tracked_models_changed = param & 0x02`; python_natnet re-requests the model
/// definitions when the latter is set).
inline constexpr std::int16_t kFrameRecording = 0x01;
inline constexpr std::int16_t kFrameModelsChanged = 0x02;

/// A NatNet stream version (major.minor); every parse after SERVERINFO branches on it.
struct Version {
  int major = 0;
  int minor = 0;
  /// 4.1+: frame blocks carry a byteCount, model datasets a sizeInBytes.
  bool has_byte_counts() const noexcept { return major > 4 || (major == 4 && minor >= 1); }
  /// The versions this decoder understands (3.0 .. 4.x).
  bool supported() const noexcept { return major == 3 || major == 4; }
  friend bool operator==(const Version&, const Version&) = default;
};

enum class Errc {
  ok,
  short_packet,         // fewer than 4 bytes, or a field runs past the end of the packet
  length_mismatch,      // nDataBytes != datagram length - 4
  wrong_message,        // message id is not the one this decoder reads
  unsupported_version,  // version outside 3.0..4.x
  negative_count,       // an int32 count or length below zero
  count_overrun,        // a count whose elements cannot fit in the bytes that remain
  unterminated_string,  // a C string without its NUL inside the packet
  byte_count_mismatch,  // 4.1+ byteCount / sizeInBytes disagrees with the parsed block
  unknown_dataset,      // a model dataset type this version cannot skip
  trailing_bytes,       // bytes left after the end of the message
};

const char* to_string(Errc e) noexcept;

/// A decode result. `field` names what was being read (static string), `offset` is the byte
/// offset in the datagram (header included) where it failed.
struct Error {
  Errc code = Errc::ok;
  const char* field = "";
  std::size_t offset = 0;
  explicit operator bool() const noexcept { return code != Errc::ok; }
  /// "count_overrun at offset 12 (rigid body count)". Allocates; not control-loop safe.
  std::string message() const;
};

struct Header {
  std::uint16_t id = 0;
  std::uint16_t n_bytes = 0;
};

/// Reads the 4-byte header and checks nDataBytes == size - 4. Control-loop safe.
Error read_header(std::span<const std::uint8_t> packet, Header& out) noexcept;

struct ServerInfo {
  std::string name;
  std::array<std::uint8_t, 4> app_version{};
  std::array<std::uint8_t, 4> natnet_version{};
  std::uint64_t clock_hz = 0;  // high-resolution clock frequency (0 in the legacy form)
  std::uint16_t data_port = 0;
  bool multicast = false;
  std::array<std::uint8_t, 4> multicast_group{};
  bool legacy = false;  // the 264-byte pre-3.0 form (no clock, port, multicast fields)
  Version version() const noexcept { return {natnet_version[0], natnet_version[1]}; }
  std::string multicast_address() const;  // "239.255.42.99"
};

/// SERVERINFO (279-byte payload, or the 264-byte legacy form). Allocates (name).
Error decode_server_info(std::span<const std::uint8_t> packet, ServerInfo& out);

/// The sender record a client puts in CONNECT (and DISCOVERY).
struct SenderInfo {
  std::string name;  // cut to 255 bytes; zero-padded to 256 on the wire
  std::array<std::uint8_t, 4> app_version{};
  std::array<std::uint8_t, 4> natnet_version{};
};

/// A whole CONNECT datagram (header + 264-byte sender record), byte-for-byte as NatNetLib sends
/// it. Pure; allocates the result.
std::vector<std::uint8_t> encode_connect(const SenderInfo& s);

/// CONNECT as strict servers read it: the payload must be a full 264-byte sender record (the
/// name NUL-terminated inside its 256 bytes). A short payload ("Ping\0") is length_mismatch /
/// short_packet. Allocates (name).
Error decode_connect(std::span<const std::uint8_t> packet, SenderInfo& out);

struct RigidBodyDescription {
  std::string name;
  std::int32_t id = 0;
  std::int32_t parent_id = -1;
  std::array<float, 3> offset{};
  std::int32_t n_markers = 0;
};

struct ModelDef {
  std::vector<RigidBodyDescription> rigid_bodies;
  std::vector<std::string> marker_sets;  // marker-set names
  std::int32_t n_datasets = 0;           // all datasets, of any type
};

/// MODELDEF for `v`. Rigid bodies and marker sets are kept; skeletons, force plates, devices,
/// cameras are parsed and skipped (4.1+: any type skipped by sizeInBytes). Allocates.
Error decode_model_def(std::span<const std::uint8_t> packet, Version v, ModelDef& out);

/// One rigid body of a frame, in the mocap system's world (metres).
struct RigidBody {
  std::int32_t id = 0;
  float x = 0, y = 0, z = 0;
  float qx = 0, qy = 0, qz = 0, qw = 1;
  float mean_error = 0;
  std::int16_t params = 0;
  bool tracking_valid() const noexcept { return (params & 0x01) != 0; }
};

struct LabeledMarker {
  std::int32_t id = 0;  // model id << 16 | marker id
  float x = 0, y = 0, z = 0;
  float size = 0;
  std::int16_t params = 0;  // bit 0 occluded, bit 1 point-cloud solved, bit 2 model solved
  float residual = 0;
  int model_id() const noexcept { return static_cast<int>(static_cast<std::uint32_t>(id) >> 16); }
  int marker_id() const noexcept { return static_cast<int>(id & 0xffff); }
  bool occluded() const noexcept { return (params & 0x01) != 0; }
};

/// A decoded FRAMEOFDATA in fixed storage (no allocation). Bodies/markers beyond the capacity
/// are counted in *_total but not stored.
struct Frame {
  static constexpr std::size_t kMaxBodies = core::kMaxDrones;
  static constexpr std::size_t kMaxLabeled = core::kMaxDrones;

  std::int32_t frame_number = 0;
  std::int32_t n_marker_sets = 0;
  std::int32_t n_unlabeled = 0;  // legacy "other markers"
  std::int32_t n_skeletons = 0;
  std::int32_t n_assets = 0;
  std::int32_t n_force_plates = 0;
  std::int32_t n_devices = 0;

  std::int32_t n_bodies_total = 0;
  std::size_t n_bodies = 0;
  std::array<RigidBody, kMaxBodies> bodies{};

  std::int32_t n_labeled_total = 0;
  std::size_t n_labeled = 0;
  std::array<LabeledMarker, kMaxLabeled> labeled{};

  std::uint32_t timecode = 0;
  std::uint32_t timecode_sub = 0;
  double timestamp = 0;              // s since Motive started
  std::uint64_t mid_exposure = 0;    // host clock ticks
  std::uint64_t data_received = 0;   // host clock ticks
  std::uint64_t transmit = 0;        // host clock ticks
  std::uint32_t precision_secs = 0;  // 4.1+
  std::uint32_t precision_frac = 0;  // 4.1+
  std::int16_t frame_params = 0;

  /// Motive's system latency (transmit - mid exposure), seconds; < 0 when not available.
  double system_latency_s(std::uint64_t clock_hz) const noexcept {
    if (clock_hz == 0 || mid_exposure == 0 || transmit < mid_exposure) return -1.0;
    return static_cast<double>(transmit - mid_exposure) / static_cast<double>(clock_hz);
  }
};

/// FRAMEOFDATA for `v` into `out`. No allocation, no throw: control-loop safe (it runs on the
/// mocap receiver thread's hot path).
Error decode_frame(std::span<const std::uint8_t> packet, Version v, Frame& out) noexcept;

}  // namespace skein::mocap::natnet
