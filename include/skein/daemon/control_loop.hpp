// skeind's flight path, the thread shell: ControlLoop runs ControlStep (daemon/control_step.hpp)
// on its own thread at loop.rate_hz, reading the poses and telemetry into a Snapshot; each tick
// ControlStep::control() makes the rc and actions, they go to FleetIo (notify: the asio thread
// sends the batch now), and only then ControlStep::record() writes the records, events and
// status views, and the replies, log records and status are handed on (issue #18: nothing the
// rc do not need runs between the tick's wake-up and the notify).
//
// The tick's start is rt::TickWaiter's (rt/tick_waiter.hpp): ABSOLUTE deadlines
// (clock_nanosleep TIMER_ABSTIME, CLOCK_MONOTONIC), or, with loop.align_to_mocap, a tick starts
// as soon as a mocap frame arrives (LoopIo::frames, notified by the mocap receiver thread)
// inside a window of +-half a frame period around its nominal deadline; no frame in the window
// -> it starts at the window's end, so a stalled stream never stops the loop. The nominal
// deadlines stay absolute, so the mean rate stays loop.rate_hz. An aligned tick's lateness is
// measured from the frame's receive time. start() does the real-time setup (rt/realtime.hpp:
// timer slack 1 us, loop.nice, optional SCHED_FIFO + mlockall, warnings logged before the first
// tick); the
// loop records lateness, compute time and overruns (p99 from rt::Histogram).
//
// This header also brings the rest of the flight path to its users (daemon, bench, tests):
// ControlStep, the planners (daemon/planner.hpp) and the config adapters (daemon/loop_config.hpp).
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <thread>
#include <vector>

#include "skein/daemon/control_step.hpp"
#include "skein/daemon/fleet_status.hpp"
#include "skein/daemon/loop_config.hpp"
#include "skein/daemon/loop_options.hpp"
#include "skein/daemon/planner.hpp"
#include "skein/daemon/protocol.hpp"
#include "skein/mocap/pose_buffer.hpp"
#include "skein/rt/frame_signal.hpp"
#include "skein/rt/histogram.hpp"
#include "skein/rt/realtime.hpp"
#include "skein/rt/seqlock.hpp"
#include "skein/rt/spsc_ring.hpp"
#include "skein/rt/tick_waiter.hpp"
#include "skein/tello/fleet_io.hpp"

namespace skein::daemon {

class FlightLogger;

using rt::Histogram;

// ---- the thread shell ---------------------------------------------------------------------

/// Everything the loop talks to (owned by the daemon; must outlive the loop).
struct LoopIo {
  mocap::PoseBuffer* poses = nullptr;  // slot i = drone i
  tello::FleetIo* fleet = nullptr;
  rt::SpscRing<OpRequest>* requests = nullptr;  // from the control socket
  rt::SpscRing<OpReply>* replies = nullptr;     // to the control socket
  FlightLogger* log = nullptr;                  // may be null
  FleetStatus* status = nullptr;
  /// Notified by the mocap Source after each frame (its on_frame callback); required when
  /// loop.align_to_mocap is on. Owned by the caller; must outlive the Source's thread.
  const rt::FrameSignal* frames = nullptr;
  /// The external leader reference (written by the DDS bridge's thread; null: none).
  const rt::Seqlock<core::ReferenceSample>* reference = nullptr;
  /// The external leader reference as a Path (the DDS bridge's thread writes it; null: none).
  /// Copied into the loop only when its version changed (it is ~10 KB).
  const rt::Seqlock<core::ReferencePath>* path = nullptr;
  /// The remote leader's share (dds.remote_leader; written by the DDS bridge's thread; null:
  /// none).
  const rt::Seqlock<core::RemoteLeaderSample>* remote_leader = nullptr;
  /// Formation switches across daemons (core/cross_switch.hpp; the DDS bridge's other ends):
  /// the follower daemons' states in (n_followers of them, dds.follower_daemons' order), this
  /// daemon's shared switch out (a leader's daemon with follower daemons), its follower state
  /// out (a follower daemon). Null: none.
  const rt::Seqlock<core::FollowerSample>* followers = nullptr;
  std::size_t n_followers = 0;
  rt::Seqlock<core::SharedSwitch>* shared_switch = nullptr;
  rt::Seqlock<core::FollowerSample>* follower_state = nullptr;
};

class ControlLoop {
 public:
  /// `mocap_rate_hz` sizes the align_to_mocap window (ignored when that is off). Throws
  /// std::invalid_argument for a rate out of (0, 1000], or alignment without io.frames or with
  /// mocap_rate_hz < rate_hz.
  ControlLoop(ControlStep& step, LoopIo io, const LoopOptions& cfg, double mocap_rate_hz = 0.0);
  ~ControlLoop();  // stop()
  ControlLoop(const ControlLoop&) = delete;
  ControlLoop& operator=(const ControlLoop&) = delete;

  /// Real-time setup (mlockall, SCHED_FIFO if configured, warnings logged), then starts the
  /// thread. Never call from the loop.
  void start();
  /// Stops and joins. Idempotent.
  void stop();

  /// Requests from the daemon's own thread (signals: land all on SIGTERM, reload on SIGHUP):
  /// a second SPSC pair so that the control socket stays the only producer of its ring.
  /// Single producer: the daemon's main thread.
  bool push_local(const OpRequest& r) noexcept { return local_in_.push(r); }
  bool pop_local_reply(OpReply& r) noexcept { return local_out_.pop(r); }
  /// Ids of local requests carry this bit, so replies are routed back here.
  static constexpr std::uint64_t kLocalBit = 1ULL << 63;

  /// Ticks started by a mocap frame (align_to_mocap), and ticks that reached the window's end
  /// without one. Any thread.
  std::uint64_t aligned_ticks() const noexcept { return waiter_.aligned(); }
  std::uint64_t unaligned_ticks() const noexcept { return waiter_.unaligned(); }

  /// Ticks completed (the watchdog's heartbeat). Any thread.
  std::uint64_t heartbeat() const noexcept { return heartbeat_.load(std::memory_order_acquire); }
  /// Debug only (skeind --debug-allow-stall, SIGUSR1): the loop sleeps `ms` at its next tick,
  /// so the heartbeat stops. Any thread.
  void request_stall(int ms) noexcept { stall_ms_.store(ms, std::memory_order_release); }

 private:
  void run() noexcept;
  // The parts of a tick. Control-loop safe.
  void read_inputs() noexcept;
  std::size_t take_requests() noexcept;
  // control_fleet(), then each rc_chunk drones' law and their rc handed over (send_rc,
  // FleetIo::rc_ready), then notify(wake_ns) (FleetIo::rc_sent_tick_ns). Control-loop safe.
  void control_and_send(const Snapshot& s, std::int64_t wake_ns) noexcept;
  void send_rc(std::size_t begin, std::size_t end) noexcept;  // mailboxes + actions of [b, e)
  void deliver_replies() noexcept;
  void log_timing(std::int64_t wake, std::int64_t late, std::int64_t compute,
                  bool overrun) noexcept;
  void publish_status(std::uint64_t beat, std::int64_t wake_ns) noexcept;

  ControlStep& step_;
  LoopIo io_;
  LoopOptions cfg_;
  std::int64_t align_half_ns_ = 0;  // half the align window; 0 = not aligned
  rt::TickWaiter waiter_;
  Outputs out_;
  std::vector<DroneSnapshot> snap_;
  std::vector<OpRequest> ops_;
  core::ReferenceSample ref_;
  core::ReferencePath path_;        // the loop's copy of io_.path
  std::uint64_t path_version_ = 0;  // io_.path's version when path_ was copied
  core::RemoteLeaderSample remote_;
  std::array<core::FollowerSample, core::kMaxFollowerDaemons> followers_{};
  std::vector<std::uint32_t> sent_seq_;
  std::vector<OpReply> backlog_;  // replies the ring refused, retried next tick
  std::size_t n_backlog_ = 0;
  rt::SpscRing<OpRequest> local_in_{8};
  rt::SpscRing<OpReply> local_out_{8};
  Histogram lateness_, compute_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> go_{false};
  std::atomic<std::uint64_t> heartbeat_{0};
  std::atomic<int> stall_ms_{0};
  rt::ThreadId tid_;  // the loop thread's kernel id (its nice value is set by id)
  std::uint64_t overruns_ = 0, late_ = 0, dropped_replies_ = 0, dropped_logs_ = 0;
  double lat_p99_ = 0, comp_p99_ = 0;  // refreshed every 50 ticks
  std::thread thread_;
};

}  // namespace skein::daemon
