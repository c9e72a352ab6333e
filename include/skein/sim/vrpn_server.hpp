// The simulated mocap's VRPN server (TCP-only mode, port 3883 by default): swaps cookies with each
// client, announces one sender per rigid body (the tracker is named after the body) and the
// `vrpn_Tracker Pos_Quat` type, then streams a Pos_Quat message per visible body per frame.
//
// Driven by the sim's single thread, no threads of its own: call poll() often (it accepts
// clients, reads their cookies, flushes pending output; never blocks) and send_frame() at the
// mocap rate. Sockets are non-blocking; a client that cannot keep up (over 1 MiB queued) is
// dropped. UDP mode (the callback handshake) is not served.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "skein/core/geometry.hpp"

namespace skein::sim {

class VrpnServer {
 public:
  /// Binds and listens on ip:port. Throws std::runtime_error naming the address on failure.
  /// `trackers` are the rigid-body names, in sender-id order.
  VrpnServer(const std::string& ip, int port, std::vector<std::string> trackers);
  ~VrpnServer();
  VrpnServer(const VrpnServer&) = delete;
  VrpnServer& operator=(const VrpnServer&) = delete;

  /// Accepts, reads cookies, flushes queued output. Non-blocking.
  void poll();

  struct Body {
    std::size_t tracker = 0;  // index into `trackers`
    core::Vec3 position;      // already in the mocap world's convention (m)
    core::Quat orientation;
  };
  /// Sends one Pos_Quat per body (occluded bodies are simply left out, as real servers do),
  /// stamped with the wall-clock capture time. Non-blocking.
  void send_frame(const std::vector<Body>& bodies, std::int64_t capture_wall_ns);

  /// Clients that completed the cookie exchange.
  std::size_t client_count() const;
  /// The listening socket (for an external poll loop).
  int fd() const { return listen_fd_; }

  /// Encoders, exposed for tests (pinned against hand-written bytes).
  static std::vector<std::uint8_t> encode_description(std::int32_t type, std::int32_t id,
                                                      const std::string& name, std::int32_t sec,
                                                      std::int32_t usec, std::int32_t seq);
  static std::vector<std::uint8_t> encode_pos_quat(std::int32_t sender, std::int32_t type,
                                                   const core::Vec3& p, const core::Quat& q,
                                                   std::int32_t sec, std::int32_t usec,
                                                   std::int32_t seq);

 private:
  struct Client {
    int fd = -1;
    bool cookie_received = false;
    std::vector<std::uint8_t> in;   // partial cookie
    std::vector<std::uint8_t> out;  // queued bytes
  };
  void queue(Client& c, const std::vector<std::uint8_t>& bytes);
  void flush(Client& c);
  void greet(Client& c);

  int listen_fd_ = -1;
  std::vector<std::string> trackers_;
  std::vector<Client> clients_;
  std::int32_t seq_ = 0;
};

}  // namespace skein::sim
