// The simulated mocap's VRPN server (port 3883 by default), serving both ways a VRPN client
// connects (facts and sources: skein/mocap/vrpn.hpp):
//   - `Tracker0@tcp://host:3883`: the client connects to TCP ip:port; the connection is TCP-only,
//     poses go over TCP.
//   - `Tracker0@host` (the library's default): the client sends a UDP connection request
//     "<ip> <port>\0" to UDP ip:port; the server connects back to that TCP port, announces a UDP
//     port of its own (UDP_DESCRIPTION), and once the client's UDP_DESCRIPTION has arrived the
//     poses go in UDP datagrams to the client's UDP port (until then over TCP).
// On every connection: cookies both ways, then the server's sender descriptions (one per rigid
// body: the tracker is named after the body) and type descriptions (`vrpn_Tracker Pos_Quat`,
// `vrpn_Base ping_message`, `vrpn_Base pong_message`), then a Pos_Quat per visible body per frame.
// The client's own descriptions are read, and each `vrpn_Base ping_message` from a tracker the
// server serves is answered with a `vrpn_Base pong_message` from that tracker, as the library's
// servers do (options.answer_pings = false reproduces a server that does not: a real client then
// prints "No response from server for >= 3 seconds" while poses still arrive).
//
// Driven by the sim's single thread, no threads of its own: call poll() often (it accepts
// clients, reads requests, cookies and messages, flushes pending output; never blocks) and
// send_frame() at the mocap rate. Sockets are non-blocking; a client that cannot keep up (over
// 1 MiB queued on TCP) is dropped.
#pragma once

#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include "skein/core/geometry.hpp"

namespace skein::sim {

struct VrpnServerOptions {
  bool answer_pings = true;  // sim.vrpn.answer_pings
};

class VrpnServer {
 public:
  /// Binds and listens on TCP ip:port and binds UDP ip:port (connection requests). Throws
  /// std::runtime_error naming the address on failure. `trackers` are the rigid-body names, in
  /// sender-id order.
  VrpnServer(const std::string& ip, int port, std::vector<std::string> trackers,
             VrpnServerOptions options = {});
  ~VrpnServer();
  VrpnServer(const VrpnServer&) = delete;
  VrpnServer& operator=(const VrpnServer&) = delete;

  /// Accepts, serves connection requests, reads cookies and messages, flushes queued output.
  /// Non-blocking.
  void poll();

  struct Body {
    std::size_t tracker = 0;  // index into `trackers`
    core::Vec3 position;      // already in the mocap world's convention (m)
    core::Quat orientation;
  };
  /// Sends one Pos_Quat per body (occluded bodies are simply left out, as real servers do),
  /// stamped with the wall-clock capture time: over UDP to clients that gave a UDP port on the
  /// call-back path, over TCP to the others. Non-blocking.
  void send_frame(const std::vector<Body>& bodies, std::int64_t capture_wall_ns);

  /// Clients that completed the cookie exchange.
  std::size_t client_count() const;
  /// Clients whose poses go over UDP.
  std::size_t udp_client_count() const;

  struct Counters {
    std::uint64_t udp_requests = 0;       // well-formed connection requests served
    std::uint64_t bad_requests = 0;       // requests the library would ignore (see the log)
    std::uint64_t callback_failures = 0;  // call-backs whose TCP connect failed
    std::uint64_t pings = 0;              // pings received (any tracker)
    std::uint64_t pongs = 0;              // pongs sent
    std::uint64_t malformed = 0;          // client streams with broken framing (dropped)
    std::string last_error;               // why the last request/stream was refused
  };
  const Counters& counters() const { return counters_; }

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
    bool connecting = false;  // call-back connect in progress
    bool callback = false;    // came by a UDP request (not TCP-only)
    bool cookie_received = false;
    std::string peer;               // "ip port" of a call-back (duplicate requests)
    std::vector<std::uint8_t> in;   // received bytes not yet framed
    std::vector<std::uint8_t> out;  // queued TCP bytes
    int udp_in = -1;                // our UDP port announced to a call-back client
    int udp_out = -1;               // connected to the client's UDP port (its UDP_DESCRIPTION)
    std::int32_t tcp_seq = 0, udp_seq = 0;
    std::unordered_map<std::int32_t, std::string> senders;  // the client's sender ids
    std::int32_t ping_type = INT32_MIN;                     // the client's id of ping_message
  };
  void queue(Client& c, const std::vector<std::uint8_t>& bytes);
  void flush(Client& c);
  void greet(Client& c);
  void close_client(Client& c);
  void serve_requests();
  void read_client(Client& c);
  void read_udp(Client& c);
  // Returns false when the stream is broken (the client is dropped).
  bool consume(Client& c, std::vector<std::uint8_t>& bytes);
  void handle(Client& c, std::int32_t type, std::int32_t sender, const std::uint8_t* body,
              std::size_t len);

  std::string ip_;
  int listen_fd_ = -1;
  int udp_fd_ = -1;
  std::vector<std::string> trackers_;
  VrpnServerOptions options_;
  std::vector<Client> clients_;
  Counters counters_;
};

}  // namespace skein::sim
