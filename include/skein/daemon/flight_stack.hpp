// The flight stack: every part that flies the fleet, built once from a config and in one order,
// for skeind (run_daemon) and skein-bench (the fleet run) alike:
//   pose buffer -> frame signal -> mocap source (binding and frame callbacks) -> FleetIo ->
//   request/reply rings -> flight logger -> FleetStatus -> planner -> ControlStep -> ControlLoop.
// The members are declared in that order, so destruction is the reverse and safe: the loop stops
// before anything it uses goes, the frame signal outlives the source's receiver thread.
// What is not here stays with the caller: signals, the watchdog, the control socket and the
// flights (begin_flight/end_flight) in skeind; the sniffer and the measured window in the bench.
// Nothing here runs in the control loop. Not control-loop safe (every member function).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "skein/config/config.hpp"
#include "skein/core/preflight.hpp"
#include "skein/daemon/control_loop.hpp"
#include "skein/daemon/fleet_status.hpp"
#include "skein/daemon/flight_log.hpp"
#include "skein/daemon/ident_worker.hpp"
#include "skein/daemon/protocol.hpp"
#include "skein/mocap/pose_buffer.hpp"
#include "skein/mocap/source.hpp"
#include "skein/rt/frame_signal.hpp"
#include "skein/rt/seqlock.hpp"
#include "skein/rt/spsc_ring.hpp"
#include "skein/tello/fleet_io.hpp"

namespace skein::daemon {

/// Where the switch planner runs.
enum class PlannerKind {
  thread,  // ThreadPlanner: its own thread (skeind, the bench)
  inline_  // InlinePlanner: on the loop's thread (tests)
};

/// The few things that differ between the programs that build a stack.
struct FlightStackOptions {
  PlannerKind planner = PlannerKind::thread;
  /// Called on the source's receiver thread after each frame (after the frame signal), with the
  /// frame's receive time (CLOCK_MONOTONIC ns); e.g. the bench records the daemon's own receive
  /// stamps. Must be cheap and must outlive the stack's source. Empty: nothing.
  std::function<void(std::int64_t rx_ns)> on_frame;
  /// Each mocap binding change, as a line (receiver thread). Empty: logged with spdlog::warn.
  std::function<void(const std::string& line)> on_binding;
};

class FlightStack {
 public:
  /// Builds every part (binds no socket yet: start_io() does). Throws std::runtime_error("no mocap
  /// backend for the configured protocol") when the config names no backend this build has, and
  /// whatever a part's constructor throws (e.g. std::invalid_argument from the loop).
  explicit FlightStack(config::Config cfg, FlightStackOptions options = {});
  ~FlightStack();  // stop()
  FlightStack(const FlightStack&) = delete;
  FlightStack& operator=(const FlightStack&) = delete;

  /// Starts the inputs and outputs: the mocap source, then the Tello fleet I/O (binds its
  /// sockets; throws std::runtime_error naming the address on failure). With loop.sched_fifo the
  /// mocap receiver and the asio thread go SCHED_FIFO too (rt::chain_priorities; a refusal is a
  /// warning and they run SCHED_OTHER).
  void start_io();
  /// Starts the control loop's thread (after start_io(); skeind starts its control socket between
  /// the two).
  void start_loop();
  /// Stops the control loop (joins its thread). Idempotent.
  void stop_loop();
  /// Stops the fleet I/O, then the mocap source. Idempotent; call after stop_loop().
  void stop_io();
  void start() {
    start_io();
    start_loop();
  }
  void stop() {
    stop_loop();
    stop_io();
  }

  /// The status JSON the control socket serves (`skeinctl status`): the fleet's status, the
  /// counters of every part, the mocap source's state and each drone's body binding. Called from
  /// the control socket's thread.
  nlohmann::json status_json() const;

  /// The preflight checks (core/preflight.hpp) on the lab as it is now: every drone's Tello
  /// telemetry, its body binding, its latest mocap sample and the source's figures for its body,
  /// against the config's preflight: thresholds and limits. Called from the control socket's
  /// thread (`preflight`, and before each `start`); never from the loop.
  std::vector<core::PreflightCheck> preflight() const;
  /// preflight(), repeated every 100 ms for up to preflight.settle_s while every failing check
  /// is only settling (a state stream that just started): what `start` decides on. Blocks the
  /// calling thread for at most settle_s.
  std::vector<core::PreflightCheck> preflight_settled() const;

  const config::Config& config() const noexcept { return cfg_; }  // as built (reloads not seen)
  const std::vector<std::string>& names() const noexcept { return names_; }
  std::size_t size() const noexcept { return names_.size(); }
  ControlLoop& loop() noexcept { return loop_; }
  const ControlLoop& loop() const noexcept { return loop_; }
  tello::FleetIo& fleet() noexcept { return fleet_; }
  FleetStatus& status() noexcept { return status_; }
  const FleetStatus& status() const noexcept { return status_; }
  FlightLogger& logger() noexcept { return logger_; }
  mocap::SourceStats source_stats() const { return source_->stats(); }
  /// The rings of operator requests into the loop and its replies (the control socket's ends).
  rt::SpscRing<OpRequest>& requests() noexcept { return requests_; }
  rt::SpscRing<OpReply>& replies() noexcept { return replies_; }
  /// The latest mocap sample of each drone (the DDS bridge reads poses and capture times).
  const mocap::PoseBuffer& poses() const noexcept { return poses_; }
  /// The external leader reference into the loop (the DDS bridge is its one writer).
  rt::Seqlock<core::ReferenceSample>& reference() noexcept { return reference_; }
  /// The external leader reference as a Path (nav_msgs/Path; the DDS bridge is its one writer).
  rt::Seqlock<core::ReferencePath>& path() noexcept { return path_; }
  /// The remote leader's share into the loop (dds.remote_leader; the DDS bridge writes it).
  rt::Seqlock<core::RemoteLeaderSample>& remote_leader() noexcept { return remote_leader_; }
  /// Formation switches across daemons (core/cross_switch.hpp): follower daemon k's state into
  /// the loop (dds.follower_daemons[k]; the bridge writes it), the loop's shared switch and its
  /// follower state out (the bridge reads them).
  rt::Seqlock<core::FollowerSample>& follower(std::size_t k) noexcept { return followers_[k]; }
  const rt::Seqlock<core::SharedSwitch>& shared_switch() const noexcept { return shared_switch_; }
  const rt::Seqlock<core::FollowerSample>& follower_state() const noexcept {
    return follower_state_;
  }

 private:
  LoopIo loop_io() noexcept;  // the addresses of the members above loop_ (built before it)
  void set_chain_fifo();      // start_io with loop.sched_fifo: receiver and asio thread FIFO
  void set_chain_nice();      // start_io with loop.nice != 0: receiver and asio thread reniced

  const config::Config cfg_;
  const std::vector<std::string> names_;
  std::function<void(std::int64_t)> on_frame_;  // before the source: its thread calls it
  mocap::PoseBuffer poses_;
  rt::FrameSignal frames_;  // outlives the source: its thread notifies it after each frame
  std::unique_ptr<mocap::Source> source_;
  tello::FleetIo fleet_;
  rt::SpscRing<OpRequest> requests_;
  rt::SpscRing<OpReply> replies_;
  FlightLogger logger_;
  FleetStatus status_;
  rt::Seqlock<core::ReferenceSample> reference_;
  rt::Seqlock<core::ReferencePath> path_;
  rt::Seqlock<core::RemoteLeaderSample> remote_leader_;
  std::array<rt::Seqlock<core::FollowerSample>, core::kMaxFollowerDaemons> followers_;
  rt::Seqlock<core::SharedSwitch> shared_switch_;
  rt::Seqlock<core::FollowerSample> follower_state_;
  std::unique_ptr<Planner> planner_;
  IdentWorker ident_;  // before step_: the loop hands it finished identification records
  ControlStep step_;
  ControlLoop loop_;
};

}  // namespace skein::daemon
