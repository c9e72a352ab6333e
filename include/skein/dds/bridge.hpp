// The DDS bridge (issue 15): skeind's flight on ROS 2-compatible DDS topics (dds/names.hpp
// lists them), and the external leader reference from DDS into the loop. One thread of its own,
// never the loop's: it reads what the loop already publishes (FleetStatus, the seqlock views
// `skeinctl status` reads: each drone's DroneRecord and the fleet header) and what the loop
// reads (the PoseBuffer's mocap samples: orientation and capture time), every
// dds.publish_divisor loop periods, half a loop period after the tick (dds/publish_phase.hpp:
// after the tick's rc went out, before the next tick's frame -> rc chain), at nice 5; the loop
// does no work for it. A received
// <ns>/leader/reference PoseStamped crosses into the loop through one rt::Seqlock
// (FlightStack::reference()), read by the loop each tick and flown when the trajectory is
// "external" (core/external_reference.hpp: geofence, speed limit, staleness). A received
// <ns>/leader/path nav_msgs/Path is converted (dds::path_from: at most core::kMaxPathPoses poses,
// stamps onto CLOCK_MONOTONIC) into a core::ReferencePath and crosses through one more seqlock
// (FlightStack::path()); the loop copies it when its version changes and samples it each tick
// (core/reference_path.hpp). A refused Path is counted (paths_rejected) and logged.
//
// Several daemons (core/remote_leader.hpp): a daemon with its own leader writes
// <ns>/leader/share (skein_msgs/LeaderShare: the leader's latest mocap sample, its velocity, the
// trajectory's acceleration and time, formation, fleet state, the sample's age at sending and
// its CLOCK_MONOTONIC capture time) once per loop tick with a new leader sample, from the same
// views, right after the tick's rc batch went out (publish_phase.hpp share_due: FleetIo's
// RcSentHook wakes the bridge; the remote leader's latency does not wait for mid-gap); a
// follower daemon (dds.remote_leader) reads it instead, into one more seqlock
// (FlightStack::remote_leader()) beside the reference.
// Formation switches across daemons (core/cross_switch.hpp): the leader's share carries the
// loop's shared switch (FlightStack::shared_switch(), its start sent as an offset from the
// share's capture time); a follower daemon writes <ns>/follower/state (skein_msgs/FollowerState:
// its drones and its ack, from FlightStack::follower_state()) every cycle with a new tick; the
// leader's daemon reads them into one seqlock per listed follower daemon (FlightStack::follower).
//
// QoS: writers reliable, volatile, keep-last 1 (serve reliable and best-effort ROS readers); the
// reference reader best-effort, keep-last 1 (matches either kind of ROS publisher); the path
// reader likewise.
// Not control-loop safe (every member).
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "skein/daemon/daemon.hpp"
#include "skein/daemon/flight_stack.hpp"
#include "skein/dds/options.hpp"
#include "skein/dds/publish_phase.hpp"

namespace skein::dds {

struct BridgeStats {
  std::uint64_t cycles = 0;           // publish cycles that found a new loop tick
  std::uint64_t references = 0;       // reference samples accepted
  std::uint64_t rejected = 0;         // reference samples refused (wrong frame, non-finite)
  std::uint64_t shares = 0;           // leader shares written (own leader) or accepted (remote)
  std::uint64_t shares_rejected = 0;  // remote: shares refused (another leader, bad values)
  std::uint64_t paths = 0;            // Paths accepted
  std::uint64_t paths_rejected = 0;   // Paths refused (frame, too many poses, stamps, values)
  std::uint64_t follower_states = 0;  // follower states written (follower) or accepted (leader)
  std::uint64_t follower_states_rejected = 0;  // leader: refused (unlisted daemon, bad values)
  std::uint64_t switches_dropped = 0;          // remote: shares taken without their bad switch part
  std::uint64_t shares_mid_gap = 0;  // own leader: shares written at mid-gap (no rc pass by then)
};

/// The bound on the DDS teardown (dds_delete of the participant and the domain), s.
inline constexpr double kTeardownTimeout_s = 5.0;

class Bridge : public daemon::Sidecar {
 public:
  /// Creates the domain (dds.domain, with dds.interface / dds.peers added to CYCLONEDDS_URI),
  /// the participant, topics, writers and the reader, and starts the thread. Throws
  /// std::runtime_error naming the failing call and Cyclone's error text.
  explicit Bridge(daemon::FlightStack& stack);
  /// Stops the thread, deletes the participant and the domain; a deletion that has not returned
  /// after kTeardownTimeout_s ends the process (std::_Exit(0)) with an error line.
  ~Bridge() override;
  Bridge(const Bridge&) = delete;
  Bridge& operator=(const Bridge&) = delete;

  BridgeStats stats() const noexcept;

 private:
  struct Dds;  // the Cyclone entities (bridge.cpp)
  void run() noexcept;
  void publish();
  void take_references();
  void take_shares();
  void take_paths();
  void take_follower_states();
  void publish_follower_state(std::int64_t mono, std::int64_t offset);
  ShareDue share_after_rc();
  void publish_share(const daemon::FleetView& fleet, const daemon::DroneRecord& record,
                     std::int64_t mono, std::int64_t offset);

  daemon::FlightStack& stack_;
  const DdsOptions opt_;
  const std::vector<std::string> names_;
  const std::int64_t loop_period_ns_;  // one loop period (publishes: every publish_divisor)
  std::unique_ptr<Dds> dds_;
  std::vector<std::int64_t> last_capture_;  // per drone: the sample last published
  std::uint64_t last_tick_ = 0;
  std::int64_t last_tick_ns_ = 0;  // that tick's wake-up (FleetView::tick_ns): the publish phase
  std::int64_t last_status_ns_ = 0, last_battery_ns_ = 0;
  std::uint32_t ref_seq_ = 0;
  std::uint32_t path_seq_ = 0;
  int leader_ = -1;  // the leader's index among this daemon's drones (-1: remote)
  std::uint32_t share_seq_ = 0;
  std::int64_t last_share_capture_ = 0;
  std::int64_t shared_tick_ns_ = 0;  // the tick (FleetView::tick_ns) the last share was for
  std::atomic<bool> stop_{false};
  std::uint32_t follower_seq_ = 0;
  std::atomic<std::uint64_t> cycles_{0}, references_{0}, rejected_{0}, shares_{0},
      shares_rejected_{0}, paths_{0}, paths_rejected_{0}, follower_states_{0},
      follower_states_rejected_{0}, switches_dropped_{0}, shares_mid_gap_{0};
  std::vector<long> threads_before_;  // this process's threads before Cyclone's (their nice)
  std::thread thread_;
};

/// The bridge for skeind (daemon::SidecarFactory): null when dds.enabled is false.
std::unique_ptr<daemon::Sidecar> make_bridge(daemon::FlightStack& stack);

}  // namespace skein::dds
