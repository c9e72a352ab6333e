// The one small interface every mocap backend (NatNet, VRPN) sits behind. A Source owns its
// receiver thread; it writes each bound body's latest pose into the PoseBuffer and keeps
// per-body rate and latency figures (latency is data, not a log line).
#pragma once

#include <cerrno>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "skein/mocap/options.hpp"
#include "skein/mocap/pose_buffer.hpp"

namespace skein::mocap {

// BodyBinding and SourceOptions: mocap/options.hpp (the config's drones -> bindings:
// config::bindings_for in config/to_parts.hpp).

struct BodyStats {
  std::string name;
  std::uint64_t samples = 0;  // valid poses written
  std::uint64_t invalid = 0;  // frames where the body was not tracking-valid
  double rate_hz = 0.0;       // recent valid-sample rate
  double latency_ms = 0.0;    // recent mean (receive - capture) per body
  double max_latency_ms = 0.0;
  std::string binding = "waiting";  // core::to_string(BindState) of the body's binding
  std::string binding_detail;       // why it is not bound ("" when bound)
};

struct SourceStats {
  std::string protocol;  // "natnet 3.0", "vrpn 07.35", ...
  bool connected = false;
  std::uint64_t frames = 0;          // frames/messages decoded
  std::uint64_t malformed = 0;       // packets rejected by the decoder
  std::uint64_t oversize = 0;        // datagrams longer than the protocol's maximum (NatNet)
  std::uint64_t unknown_source = 0;  // datagrams not from the configured server (NatNet)
  std::uint64_t unexpected = 0;      // well-formed messages the client does not use: other
                                     // message ids, frames before the handshake (NatNet)
  std::uint64_t unknown_body = 0;    // bodies in the stream with no binding
  std::uint64_t reconnects = 0;
  // VRPN server liveness: the client pings the server once a second per bound tracker and
  // times each pong (the library's clients ping; servers answer). Zero for NatNet.
  std::uint64_t pings = 0;        // pings sent
  std::uint64_t pongs = 0;        // pongs received
  double ping_rtt_ms = 0.0;       // latest ping -> pong round trip
  double ping_rtt_max_ms = 0.0;   // largest since start
  bool pong_overdue = false;      // a ping unanswered >= 3 s (where a VRPN client starts warning)
  std::vector<BodyStats> bodies;  // in binding order
};

class Source {
 public:
  virtual ~Source() = default;
  /// Starts the receiver thread (binds sockets, handshakes, reconnects by itself).
  /// Never call from the control loop. Throws std::runtime_error if a socket cannot be bound.
  virtual void start() = 0;
  /// Stops and joins the receiver thread. Idempotent. Never call from the control loop.
  virtual void stop() = 0;
  /// A snapshot of the figures; thread-safe; allocates (not control-loop safe).
  virtual SourceStats stats() const = 0;
  /// Called on the receiver thread after all bound bodies of one frame were written, with the
  /// frame's receive time (CLOCK_MONOTONIC ns). Set before start(). Must be cheap and non-blocking.
  void set_on_frame(std::function<void(std::int64_t)> cb) { on_frame_ = std::move(cb); }
  /// Called on the receiver thread (never the control loop) with a line to log each time a
  /// binding changes state ("uav2: mocap body 'uav2' is not in the server's model definitions").
  /// Set before start(). May allocate and log.
  void set_on_binding(std::function<void(const std::string&)> cb) { on_binding_ = std::move(cb); }
  /// Puts the receiver thread at SCHED_FIFO `priority` (rt::set_fifo), after start(): skeind does
  /// so when loop.sched_fifo is on (rt::chain_priorities). 0 or the error number; ESRCH when it
  /// is not running, ENOTSUP for a backend that keeps its receiver SCHED_OTHER (VRPN). The
  /// receiver blocks in poll(2) between datagrams. Never call from the control loop.
  virtual int set_fifo(int priority) noexcept {
    (void)priority;
    return ENOTSUP;
  }
  /// The receiver thread's nice value (rt::set_nice; loop.nice, for the frame -> rc chain under
  /// SCHED_OTHER), after start(). 0 or the error number; ESRCH when it is not running, ENOTSUP for
  /// a backend without a receiver thread of its own. Never call from the control loop.
  virtual int set_nice(int nice) noexcept {
    (void)nice;
    return ENOTSUP;
  }

 protected:
  std::function<void(std::int64_t)> on_frame_;
  std::function<void(const std::string&)> on_binding_;
};

/// The backend named by `cfg.protocol`. Not control-loop safe.
std::unique_ptr<Source> make_source(const SourceOptions& cfg, std::vector<BodyBinding> bindings,
                                    PoseBuffer& buffer);

}  // namespace skein::mocap
