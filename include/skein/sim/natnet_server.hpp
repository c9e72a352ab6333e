// The simulated Motive: a NatNet server on UDP speaking the real wire protocol (versions 3.0,
// 3.1, 4.0, 4.1). The encoders are written from the protocol facts (shared/reference/
// mocap-protocols.md), independently of the decoder in mocap/natnet.cpp, and are pinned by the
// real capture (tests/mocap/test_natnet_server.cpp). Sim side only: never used by the daemon's
// control loop. Single-threaded: call poll() and send_frame() from the same thread.
#pragma once

#include <netinet/in.h>

#include <cstdint>
#include <string>
#include <vector>

#include "skein/config/config.hpp"
#include "skein/core/geometry.hpp"
#include "skein/mocap/natnet.hpp"

namespace skein::sim {

/// A rigid body the server describes in MODELDEF.
struct NatNetModel {
  std::string name;
  int id = 0;
};

struct NatNetFrameBody {
  int id = 0;
  core::Vec3 position = core::Vec3::Zero();  // mocap world convention (metres)
  core::Quat orientation = core::Quat::Identity();
  float mean_error = 0.0f;
  bool valid = true;  // params bit 0x01
};

struct NatNetMarkerSet {
  std::string name;
  std::vector<std::array<float, 3>> markers;
};

struct NatNetLabeledMarker {
  std::int32_t id = 0;  // model id << 16 | marker id
  std::array<float, 3> position{};
  float size = 0;
  std::int16_t params = 0;
  float residual = 0;
};

/// One frame to send. Bodies are already in the mocap world (the sim uses core::pose_to_mocap).
/// Timestamps are host clock ticks at the server's clock_hz; 0 means "now" for transmit.
struct FrameIn {
  std::int32_t frame = 0;
  std::vector<NatNetFrameBody> bodies;
  std::vector<NatNetMarkerSet> marker_sets;     // optional
  std::vector<std::array<float, 3>> unlabeled;  // optional legacy markers
  std::vector<NatNetLabeledMarker> labeled;     // optional
  std::uint32_t timecode = 0, timecode_sub = 0;
  double timestamp = 0.0;  // s
  std::uint64_t mid_exposure = 0, data_received = 0, transmit = 0;
  std::uint32_t precision_secs = 0, precision_frac = 0;  // 4.1+
  std::int16_t frame_params = 0;
};

struct ServerInfoIn {
  std::string name = "Motive";
  std::array<std::uint8_t, 4> app_version{2, 1, 0, 0};
  mocap::natnet::Version version{3, 0};
  std::uint64_t clock_hz = 10'000'000;
  std::uint16_t data_port = 1511;
  bool multicast = false;
  std::array<std::uint8_t, 4> multicast_group{239, 255, 42, 99};
};

// ---- encoders (whole datagrams, header included) ----
std::vector<std::uint8_t> encode_server_info(const ServerInfoIn& s);
std::vector<std::uint8_t> encode_model_def(mocap::natnet::Version v,
                                           const std::vector<NatNetModel>& models);
/// Throws std::invalid_argument for an unsupported version or a frame too big for one packet.
std::vector<std::uint8_t> encode_frame(mocap::natnet::Version v, const FrameIn& f);

/// The streaming id of each drone's body, in drone order: `configured` (sim.natnet.ids) if given,
/// a permutation of 1..N seeded by `seed` if `shuffle`, else each drone's body_id (its position
/// 1..N when it has none). Throws std::invalid_argument naming the problem (a count unlike the
/// drones', a duplicate id).
std::vector<int> streaming_ids(const std::vector<config::DroneConfig>& drones,
                               const std::vector<int>& configured, bool shuffle,
                               std::uint32_t seed);

class NatNetServer {
 public:
  /// Binds a non-blocking UDP socket on cfg.server_ip:cfg.command_port (and a sender for
  /// cfg.multicast_group:cfg.data_port if cfg.multicast). Throws std::runtime_error on failure.
  NatNetServer(const config::MocapConfig& cfg, mocap::natnet::Version version,
               std::vector<NatNetModel> models, std::uint64_t clock_hz = 10'000'000);
  ~NatNetServer();
  NatNetServer(const NatNetServer&) = delete;
  NatNetServer& operator=(const NatNetServer&) = delete;

  /// The command socket, for the sim's event loop (readable -> call poll()).
  int fd() const noexcept { return cmd_fd_; }
  /// Handles every pending command packet and expires clients silent for 10 s.
  /// `now_ns` is CLOCK_MONOTONIC (injectable for tests).
  void poll(std::int64_t now_ns);
  void poll();
  /// Encodes and sends: to the multicast group if configured (only there, as Motive does),
  /// else to every connected unicast client (the address its CONNECT came from).
  void send_frame(const FrameIn& f);
  /// Replaces the model list. As Motive does, every frame sent after a change carries the
  /// "models changed" frameParams bit (0x02) until a client asks for MODELDEF again; that
  /// MODELDEF reflects the new list.
  void set_models(std::vector<NatNetModel> models);
  const std::vector<NatNetModel>& models() const noexcept { return models_; }

  std::size_t clients() const noexcept { return clients_.size(); }
  std::uint64_t malformed() const noexcept { return malformed_; }
  /// CONNECTs whose payload is not a full 264-byte sender record: not answered, as strict servers
  /// do not answer them (the first is logged to stderr).
  std::uint64_t short_connects() const noexcept { return short_connects_; }
  std::uint64_t clock_hz() const noexcept { return clock_hz_; }
  mocap::natnet::Version version() const noexcept { return version_; }
  /// Current server clock in ticks (CLOCK_MONOTONIC scaled to clock_hz).
  std::uint64_t ticks() const noexcept;

 private:
  struct Client {
    sockaddr_in addr{};
    std::int64_t last_seen_ns = 0;
  };
  void handle(const std::uint8_t* p, std::size_t n, const sockaddr_in& from, std::int64_t now);
  void reply(const std::vector<std::uint8_t>& pkt, const sockaddr_in& to);

  config::MocapConfig cfg_;
  mocap::natnet::Version version_;
  std::vector<NatNetModel> models_;
  std::uint64_t clock_hz_;
  int cmd_fd_ = -1;
  int mc_fd_ = -1;
  sockaddr_in mc_addr_{};
  std::vector<Client> clients_;
  std::uint64_t malformed_ = 0;
  std::uint64_t short_connects_ = 0;
  bool models_changed_ = false;
};

}  // namespace skein::sim
