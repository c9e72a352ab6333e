#include "skein/mocap/natnet.hpp"

#include <algorithm>
#include <cstring>
#include <string_view>

namespace skein::mocap::natnet {
namespace {

// A bounds-checked little-endian cursor over one datagram. The first failure is kept; every
// later read then fails too, so a parse can check once at the end of a block.
class Reader {
 public:
  explicit Reader(std::span<const std::uint8_t> p, std::size_t pos = 0) noexcept
      : p_(p), pos_(pos) {}

  std::size_t pos() const noexcept { return pos_; }
  std::size_t remaining() const noexcept { return p_.size() - pos_; }
  const Error& error() const noexcept { return err_; }
  bool ok() const noexcept { return !err_; }

  bool fail(Errc c, const char* field, std::size_t at) noexcept {
    if (!err_) err_ = Error{c, field, at};
    return false;
  }

  template <class T>
  bool get(T& v, const char* field) noexcept {
    if (err_) return false;
    if (remaining() < sizeof(T)) return fail(Errc::short_packet, field, pos_);
    std::memcpy(&v, p_.data() + pos_, sizeof(T));  // the wire and all supported hosts are LE
    pos_ += sizeof(T);
    return true;
  }

  bool skip(std::size_t n, const char* field) noexcept {
    if (err_) return false;
    if (remaining() < n) return fail(Errc::short_packet, field, pos_);
    pos_ += n;
    return true;
  }

  /// An int32 count whose `min_elem` -byte elements must fit in what remains.
  bool count(std::int32_t& n, const char* field, std::size_t min_elem) noexcept {
    const std::size_t at = pos_;
    if (!get(n, field)) return false;
    if (n < 0) return fail(Errc::negative_count, field, at);
    if (static_cast<std::size_t>(n) * min_elem > remaining())
      return fail(Errc::count_overrun, field, at);
    return true;
  }

  bool cstr(std::string_view& s, const char* field) noexcept {
    if (err_) return false;
    const void* nul = std::memchr(p_.data() + pos_, 0, remaining());
    if (nul == nullptr) return fail(Errc::unterminated_string, field, pos_);
    const auto* end = static_cast<const std::uint8_t*>(nul);
    const std::size_t len = static_cast<std::size_t>(end - (p_.data() + pos_));
    s = std::string_view(reinterpret_cast<const char*>(p_.data() + pos_), len);
    pos_ += len + 1;
    return true;
  }

 private:
  std::span<const std::uint8_t> p_;
  std::size_t pos_;
  Error err_{};
};

// 4.1+: the int32 byteCount after a count. Returns the block's end offset via `end`.
bool byte_count(Reader& r, bool present, const char* field, std::size_t& end) noexcept {
  if (!present) return true;
  const std::size_t at = r.pos();
  std::int32_t n = 0;
  if (!r.get(n, field)) return false;
  if (n < 0) return r.fail(Errc::negative_count, field, at);
  if (static_cast<std::size_t>(n) > r.remaining()) return r.fail(Errc::count_overrun, field, at);
  end = r.pos() + static_cast<std::size_t>(n);
  return true;
}

bool check_end(Reader& r, bool present, const char* field, std::size_t end) noexcept {
  if (!present || !r.ok()) return r.ok();
  if (r.pos() != end) return r.fail(Errc::byte_count_mismatch, field, r.pos());
  return true;
}

Error check_message(std::span<const std::uint8_t> packet, std::uint16_t want, Header& h) noexcept {
  if (Error e = read_header(packet, h)) return e;
  if (h.id != want) return Error{Errc::wrong_message, "messageID", 0};
  return {};
}

// One 3.0+ rigid body (38 bytes).
bool read_body(Reader& r, RigidBody& b) noexcept {
  r.get(b.id, "rigid body id");
  r.get(b.x, "rigid body x");
  r.get(b.y, "rigid body y");
  r.get(b.z, "rigid body z");
  r.get(b.qx, "rigid body qx");
  r.get(b.qy, "rigid body qy");
  r.get(b.qz, "rigid body qz");
  r.get(b.qw, "rigid body qw");
  r.get(b.mean_error, "rigid body meanError");
  return r.get(b.params, "rigid body params");
}

// Rigid-body description in MODELDEF.
bool read_body_description(Reader& r, Version v, RigidBodyDescription* out) noexcept {
  std::string_view name;
  std::int32_t id = 0, parent = 0, n_markers = 0;
  std::array<float, 3> off{};
  r.cstr(name, "rigid body name");
  r.get(id, "rigid body id");
  r.get(parent, "rigid body parentId");
  for (float& f : off) r.get(f, "rigid body offset");
  if (v.major > 4 || (v.major == 4 && v.minor >= 2)) r.skip(16, "rigid body offsetQuat");
  r.count(n_markers, "rigid body nMarkers", 16);
  r.skip(static_cast<std::size_t>(n_markers) * 16, "rigid body marker offsets/labels");
  if (v.major >= 4) {
    for (std::int32_t i = 0; i < n_markers && r.ok(); ++i) {
      std::string_view m;
      r.cstr(m, "rigid body marker name");
    }
  }
  if (!r.ok()) return false;
  if (out != nullptr) {
    out->name.assign(name);
    out->id = id;
    out->parent_id = parent;
    out->offset = off;
    out->n_markers = n_markers;
  }
  return true;
}

bool skip_names(Reader& r, std::int32_t n, const char* field) noexcept {
  for (std::int32_t i = 0; i < n && r.ok(); ++i) {
    std::string_view s;
    r.cstr(s, field);
  }
  return r.ok();
}

// Per-channel data of force plates and devices in a frame.
bool skip_analog(Reader& r, const char* field) noexcept {
  std::int32_t id = 0, n_ch = 0;
  r.get(id, field);
  r.count(n_ch, field, 4);
  for (std::int32_t c = 0; c < n_ch && r.ok(); ++c) {
    std::int32_t n_frames = 0;
    r.count(n_frames, field, 4);
    r.skip(static_cast<std::size_t>(n_frames) * 4, field);
  }
  return r.ok();
}

}  // namespace

const char* to_string(Errc e) noexcept {
  switch (e) {
    case Errc::ok:
      return "ok";
    case Errc::short_packet:
      return "short_packet";
    case Errc::length_mismatch:
      return "length_mismatch";
    case Errc::wrong_message:
      return "wrong_message";
    case Errc::unsupported_version:
      return "unsupported_version";
    case Errc::negative_count:
      return "negative_count";
    case Errc::count_overrun:
      return "count_overrun";
    case Errc::unterminated_string:
      return "unterminated_string";
    case Errc::byte_count_mismatch:
      return "byte_count_mismatch";
    case Errc::unknown_dataset:
      return "unknown_dataset";
    case Errc::trailing_bytes:
      return "trailing_bytes";
  }
  return "unknown";
}

std::string Error::message() const {
  return std::string(to_string(code)) + " at offset " + std::to_string(offset) + " (" + field + ")";
}

Error read_header(std::span<const std::uint8_t> packet, Header& out) noexcept {
  if (packet.size() < 4) return Error{Errc::short_packet, "header", 0};
  std::memcpy(&out.id, packet.data(), 2);
  std::memcpy(&out.n_bytes, packet.data() + 2, 2);
  if (static_cast<std::size_t>(out.n_bytes) != packet.size() - 4)
    return Error{Errc::length_mismatch, "nDataBytes", 2};
  return {};
}

std::string ServerInfo::multicast_address() const {
  return std::to_string(multicast_group[0]) + "." + std::to_string(multicast_group[1]) + "." +
         std::to_string(multicast_group[2]) + "." + std::to_string(multicast_group[3]);
}

Error decode_server_info(std::span<const std::uint8_t> packet, ServerInfo& out) {
  Header h;
  if (Error e = check_message(packet, kServerInfo, h)) return e;
  if (h.n_bytes != kServerInfoPayload && h.n_bytes != kServerInfoLegacyPayload)
    return Error{Errc::length_mismatch, "SERVERINFO size (279 or 264)", 2};
  const std::uint8_t* p = packet.data() + 4;
  const void* nul = std::memchr(p, 0, 256);
  if (nul == nullptr) return Error{Errc::unterminated_string, "server name", 4};
  out.name.assign(reinterpret_cast<const char*>(p),
                  static_cast<std::size_t>(static_cast<const std::uint8_t*>(nul) - p));
  std::memcpy(out.app_version.data(), p + 256, 4);
  std::memcpy(out.natnet_version.data(), p + 260, 4);
  out.legacy = h.n_bytes == kServerInfoLegacyPayload;
  out.clock_hz = 0;
  out.data_port = 0;
  out.multicast = false;
  out.multicast_group = {};
  if (!out.legacy) {
    std::memcpy(&out.clock_hz, p + 264, 8);
    std::memcpy(&out.data_port, p + 272, 2);
    out.multicast = p[274] != 0;
    std::memcpy(out.multicast_group.data(), p + 275, 4);
  }
  return {};
}

std::vector<std::uint8_t> encode_connect(const SenderInfo& s) {
  std::vector<std::uint8_t> pkt(4 + kConnectPayload, 0);
  const auto n = static_cast<std::uint16_t>(kConnectPayload);
  pkt[0] = static_cast<std::uint8_t>(kConnect & 0xff);
  pkt[1] = static_cast<std::uint8_t>(kConnect >> 8);
  pkt[2] = static_cast<std::uint8_t>(n & 0xff);
  pkt[3] = static_cast<std::uint8_t>(n >> 8);
  std::memcpy(pkt.data() + 4, s.name.data(), std::min(s.name.size(), kSenderNameBytes - 1));
  std::memcpy(pkt.data() + 4 + kSenderNameBytes, s.app_version.data(), 4);
  std::memcpy(pkt.data() + 4 + kSenderNameBytes + 4, s.natnet_version.data(), 4);
  return pkt;
}

// Longer payloads are accepted: NaturalPoint's NatNetClient.py (SDK 4.1) sends a 271-byte one
// ("Ping", zeros, its version at offsets 265..268, a trailing NUL); only a payload too short to
// hold the record is refused.
Error decode_connect(std::span<const std::uint8_t> packet, SenderInfo& out) {
  Header h;
  if (Error e = check_message(packet, kConnect, h)) return e;
  if (h.n_bytes < kConnectPayload)
    return Error{Errc::short_packet, "CONNECT sender record (264 bytes)", 4};
  const std::uint8_t* p = packet.data() + 4;
  const void* nul = std::memchr(p, 0, kSenderNameBytes);
  if (nul == nullptr) return Error{Errc::unterminated_string, "sender name", 4};
  out.name.assign(reinterpret_cast<const char*>(p),
                  static_cast<std::size_t>(static_cast<const std::uint8_t*>(nul) - p));
  std::memcpy(out.app_version.data(), p + kSenderNameBytes, 4);
  std::memcpy(out.natnet_version.data(), p + kSenderNameBytes + 4, 4);
  return {};
}

Error decode_model_def(std::span<const std::uint8_t> packet, Version v, ModelDef& out) {
  Header h;
  if (Error e = check_message(packet, kModelDef, h)) return e;
  if (!v.supported()) return Error{Errc::unsupported_version, "version", 0};
  out = ModelDef{};
  const bool sized = v.has_byte_counts();
  Reader r(packet, 4);
  std::int32_t n = 0;
  r.count(n, "dataset count", sized ? 8 : 4);
  out.n_datasets = n;
  for (std::int32_t i = 0; i < n && r.ok(); ++i) {
    std::int32_t type = -1;
    const std::size_t type_at = r.pos();
    r.get(type, "dataset type");
    std::size_t end = 0;
    byte_count(r, sized, "dataset sizeInBytes", end);
    if (!r.ok()) break;
    switch (type) {
      case 0: {  // marker set: name, nMarkers, marker names
        std::string_view name;
        std::int32_t nm = 0;
        r.cstr(name, "marker set name");
        r.count(nm, "marker set nMarkers", 1);
        skip_names(r, nm, "marker set marker name");
        if (r.ok()) out.marker_sets.emplace_back(name);
        check_end(r, sized, "marker set sizeInBytes", end);
        break;
      }
      case 1: {
        RigidBodyDescription d;
        if (read_body_description(r, v, &d)) out.rigid_bodies.push_back(std::move(d));
        check_end(r, sized, "rigid body sizeInBytes", end);
        break;
      }
      default:
        if (sized) {  // 4.1+: skip any other dataset by its size
          r.skip(end - r.pos(), "dataset body");
          break;
        }
        if (type == 2) {  // skeleton: name, id, nRigidBodies, descriptions
          std::string_view name;
          std::int32_t id = 0, nb = 0;
          r.cstr(name, "skeleton name");
          r.get(id, "skeleton id");
          r.count(nb, "skeleton nRigidBodies", 33);
          for (std::int32_t b = 0; b < nb && r.ok(); ++b) read_body_description(r, v, nullptr);
        } else if (type == 3) {  // force plate
          std::string_view s;
          std::int32_t id = 0, nc = 0;
          r.get(id, "force plate id");
          r.cstr(s, "force plate serial");
          r.skip(4 + 4 + 12 + 12 * 12 * 4 + 4 * 3 * 4 + 4 + 4, "force plate geometry");
          r.count(nc, "force plate nChannels", 1);
          skip_names(r, nc, "force plate channel name");
        } else if (type == 4) {  // device
          std::string_view s;
          std::int32_t id = 0, nc = 0;
          r.get(id, "device id");
          r.cstr(s, "device name");
          r.cstr(s, "device serial");
          r.skip(8, "device type/channel data type");
          r.count(nc, "device nChannels", 1);
          skip_names(r, nc, "device channel name");
        } else if (type == 5) {  // camera: name, position, orientation
          std::string_view s;
          r.cstr(s, "camera name");
          r.skip(28, "camera pose");
        } else {
          r.fail(Errc::unknown_dataset, "dataset type", type_at);
        }
    }
  }
  if (r.ok() && r.remaining() != 0) r.fail(Errc::trailing_bytes, "end of MODELDEF", r.pos());
  return r.error();
}

Error decode_frame(std::span<const std::uint8_t> packet, Version v, Frame& out) noexcept {
  Header h;
  if (Error e = check_message(packet, kFrameOfData, h)) return e;
  if (!v.supported()) return Error{Errc::unsupported_version, "version", 0};
  const bool sized = v.has_byte_counts();
  Reader r(packet, 4);
  std::size_t end = 0;

  r.get(out.frame_number, "frameNumber");

  // Marker sets: name, nMarkers, xyz each.
  r.count(out.n_marker_sets, "marker set count", 5);
  byte_count(r, sized, "marker set byteCount", end);
  for (std::int32_t i = 0; i < out.n_marker_sets && r.ok(); ++i) {
    std::string_view name;
    std::int32_t nm = 0;
    r.cstr(name, "marker set name");
    r.count(nm, "marker set nMarkers", 12);
    r.skip(static_cast<std::size_t>(nm) * 12, "marker set markers");
  }
  check_end(r, sized, "marker set byteCount", end);

  // Legacy unlabeled markers.
  r.count(out.n_unlabeled, "unlabeled marker count", 12);
  byte_count(r, sized, "unlabeled marker byteCount", end);
  r.skip(static_cast<std::size_t>(out.n_unlabeled) * 12, "unlabeled markers");
  check_end(r, sized, "unlabeled marker byteCount", end);

  // Rigid bodies.
  out.n_bodies = 0;
  r.count(out.n_bodies_total, "rigid body count", kRigidBodyBytes);
  byte_count(r, sized, "rigid body byteCount", end);
  for (std::int32_t i = 0; i < out.n_bodies_total && r.ok(); ++i) {
    RigidBody b;
    if (read_body(r, b) && out.n_bodies < Frame::kMaxBodies) out.bodies[out.n_bodies++] = b;
  }
  check_end(r, sized, "rigid body byteCount", end);

  // Skeletons: id, nBones, bones as rigid bodies.
  r.count(out.n_skeletons, "skeleton count", 8);
  byte_count(r, sized, "skeleton byteCount", end);
  for (std::int32_t i = 0; i < out.n_skeletons && r.ok(); ++i) {
    std::int32_t id = 0, nb = 0;
    r.get(id, "skeleton id");
    r.count(nb, "skeleton nBones", kRigidBodyBytes);
    r.skip(static_cast<std::size_t>(nb) * kRigidBodyBytes, "skeleton bones");
  }
  check_end(r, sized, "skeleton byteCount", end);

  // Assets (4.1+): skipped whole by their byteCount.
  out.n_assets = 0;
  if (sized) {
    r.count(out.n_assets, "asset count", 1);
    byte_count(r, true, "asset byteCount", end);
    if (r.ok()) r.skip(end - r.pos(), "assets");
  }

  // Labeled markers: id, xyz, size, params, residual (26 bytes).
  out.n_labeled = 0;
  r.count(out.n_labeled_total, "labeled marker count", 26);
  byte_count(r, sized, "labeled marker byteCount", end);
  for (std::int32_t i = 0; i < out.n_labeled_total && r.ok(); ++i) {
    LabeledMarker m;
    r.get(m.id, "labeled marker id");
    r.get(m.x, "labeled marker x");
    r.get(m.y, "labeled marker y");
    r.get(m.z, "labeled marker z");
    r.get(m.size, "labeled marker size");
    r.get(m.params, "labeled marker params");
    if (r.get(m.residual, "labeled marker residual") && out.n_labeled < Frame::kMaxLabeled)
      out.labeled[out.n_labeled++] = m;
  }
  check_end(r, sized, "labeled marker byteCount", end);

  // Force plates, then devices.
  r.count(out.n_force_plates, "force plate count", 8);
  byte_count(r, sized, "force plate byteCount", end);
  for (std::int32_t i = 0; i < out.n_force_plates && r.ok(); ++i) skip_analog(r, "force plate");
  check_end(r, sized, "force plate byteCount", end);
  r.count(out.n_devices, "device count", 8);
  byte_count(r, sized, "device byteCount", end);
  for (std::int32_t i = 0; i < out.n_devices && r.ok(); ++i) skip_analog(r, "device");
  check_end(r, sized, "device byteCount", end);

  // Suffix.
  r.get(out.timecode, "timecode");
  r.get(out.timecode_sub, "timecodeSub");
  r.get(out.timestamp, "timestamp");
  r.get(out.mid_exposure, "cameraMidExposure");
  r.get(out.data_received, "cameraDataReceived");
  r.get(out.transmit, "transmitTimestamp");
  out.precision_secs = 0;
  out.precision_frac = 0;
  if (sized) {
    r.get(out.precision_secs, "precisionTimestampSecs");
    r.get(out.precision_frac, "precisionTimestampFracSecs");
  }
  r.get(out.frame_params, "frameParams");
  std::int32_t eod = 0;  // endOfData; its value is not checked (servers differ)
  r.get(eod, "endOfData");
  if (r.ok() && r.remaining() != 0) r.fail(Errc::trailing_bytes, "end of FRAMEOFDATA", r.pos());
  return r.error();
}

}  // namespace skein::mocap::natnet
