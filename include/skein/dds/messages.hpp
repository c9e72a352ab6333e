// Skein's records as ROS messages (the C types idlc generates from idl/skein_ros.idl), and the
// subscribed reference back into the loop's record (core::ReferenceSample). Pure: no DDS
// entities, no clock (times are passed in). Strings in a filled message point into the inputs
// (or static names): the inputs must outlive the dds_write. Not control-loop safe (the bridge's
// thread; it may allocate).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "skein/core/external_reference.hpp"
#include "skein/core/reference_path.hpp"
#include "skein/core/remote_leader.hpp"
#include "skein/daemon/fleet_status.hpp"
#include "skein/mocap/pose_buffer.hpp"
#include "skein_ros.h"

namespace skein::dds {

using PoseStamped = geometry_msgs_msg_dds__PoseStamped_;
using TransformStamped = geometry_msgs_msg_dds__TransformStamped_;
using TFMessage = tf2_msgs_msg_dds__TFMessage_;
using BatteryState = sensor_msgs_msg_dds__BatteryState_;
using FleetStatusMsg = skein_msgs_msg_dds__FleetStatus_;
using DroneStatusMsg = skein_msgs_msg_dds__DroneStatus_;
using RosTime = builtin_interfaces_msg_dds__Time_;
using LeaderShareMsg = skein_msgs_msg_dds__LeaderShare_;
using PathMsg = nav_msgs_msg_dds__Path_;
using SwitchPathMsg = skein_msgs_msg_dds__SwitchPath_;
using FollowerStateMsg = skein_msgs_msg_dds__FollowerState_;
using FollowerDroneMsg = skein_msgs_msg_dds__FollowerDrone_;

/// A ROS time (sec, nanosec) from ns since the Unix epoch (CLOCK_REALTIME, what ROS stamps with).
RosTime ros_time(std::int64_t realtime_ns) noexcept;
/// ns since the Unix epoch of a ROS time.
std::int64_t from_ros_time(const RosTime& t) noexcept;

/// A mocap sample as a PoseStamped in frame "world", stamped with its capture time on the
/// realtime clock (`mono_to_real_ns` = CLOCK_REALTIME - CLOCK_MONOTONIC, sampled by the caller).
void fill_pose(PoseStamped& m, const mocap::BodySample& s, std::int64_t mono_to_real_ns) noexcept;
/// The drone's set-point this tick (its record's setpoint and setpoint_yaw), stamped `real_ns`.
void fill_setpoint(PoseStamped& m, const daemon::DroneRecord& r, std::int64_t real_ns) noexcept;
/// world -> `child` (the drone's name) from its mocap sample, stamped with its capture time.
void fill_transform(TransformStamped& t, const mocap::BodySample& s, const char* child,
                    std::int64_t mono_to_real_ns) noexcept;
/// The Tello's battery (percent; -1 unknown: percentage NaN, present false). The Tello reports
/// no voltage, current or cells: NaN and empty, as BatteryState says for unknown values.
void fill_battery(BatteryState& b, const daemon::DroneRecord& r, std::int64_t real_ns) noexcept;
/// The fleet status: `drones[i]` is filled from `records[i]` and `names[i]`; `source` is the
/// sending daemon's dds.daemon_id (several daemons publish one <ns>/status: it says whose this
/// is). Strings point into the arguments (keep them alive for the write).
void fill_status(FleetStatusMsg& m, std::vector<DroneStatusMsg>& drones,
                 const daemon::FleetView& fleet, const std::vector<daemon::DroneRecord>& records,
                 const std::vector<std::string>& names, std::int64_t real_ns,
                 const char* source) noexcept;

/// The reference from a received PoseStamped (frame "world" or empty: Skein's world frame, Z up),
/// with its arrival time. nullopt for another frame or non-finite numbers; `why` says which.
std::optional<core::ReferenceSample> reference_from(const PoseStamped& m, std::int64_t receive_ns,
                                                    std::string& why);

/// A received nav_msgs/Path into `out` (core/reference_path.hpp): each pose's stamp moved onto
/// CLOCK_MONOTONIC (`mono_to_real_ns` = CLOCK_REALTIME - CLOCK_MONOTONIC, sampled by the caller),
/// its yaw from its orientation, out.receive_ns = receive_ns. False, `why` saying what is wrong,
/// for: another frame (the Path's header or a pose's: "world" or empty), more than
/// core::kMaxPathPoses poses, none, a zero stamp, non-finite numbers or a zero orientation, stamps
/// not strictly increasing. `out` is scratch on failure (the caller keeps its last good one).
bool path_from(const PathMsg& m, std::int64_t receive_ns, std::int64_t mono_to_real_ns,
               core::ReferencePath& out, std::string& why);

/// What the leader share is made of (the leader's daemon's views; the bridge fills it).
struct ShareSource {
  const char* daemon_id = "";  // dds.daemon_id
  const char* leader = "";     // the leader's name
  std::uint32_t seq = 0;
  mocap::BodySample pose;              // the leader's latest mocap sample
  daemon::DroneRecord record;          // the leader's record (velocity, flight, pose_ok)
  daemon::FleetView fleet;             // state, formation, trajectory time
  double acceleration[3] = {0, 0, 0};  // the trajectory's at trajectory_time (0 off-track)
  std::int64_t send_ns = 0;            // now, CLOCK_MONOTONIC
  std::int64_t mono_to_real_ns = 0;    // CLOCK_REALTIME - CLOCK_MONOTONIC
  core::SharedSwitch sw;  // the loop's switch across daemons (start_s on CLOCK_MONOTONIC, s)
  const core::FollowerSample* followers = nullptr;  // its own followers (null: none shared)
};
/// The leader share (<ns>/leader/share): strings point into `src` (keep it alive for the write);
/// the switch's paths go into `paths` (resized to the switch's drones; kept for the write). The
/// switch's start is sent as an offset from the pose's capture time (core/cross_switch.hpp).
void fill_share(LeaderShareMsg& m, const ShareSource& src, std::vector<SwitchPathMsg>& paths);
/// The same with the sender's own followers (src.followers' active drones) in `followers` (kept
/// for the write); the one above sends none.
void fill_share(LeaderShareMsg& m, const ShareSource& src, std::vector<SwitchPathMsg>& paths,
                std::vector<FollowerDroneMsg>& followers);

/// The remote leader sample from a received share, with its arrival (CLOCK_MONOTONIC ns).
/// nullopt for another leader than `want_leader` (dds.remote_leader), an unknown fleet state or
/// non-finite numbers; `why` says which. A bad switch part (too many paths, a name missing or
/// too long) drops only the switch (sw.id 0: B keeps its leader) and says why in `switch_why`
/// (when given; emptied otherwise). A bad followers part (more than core::kMaxDaemonDrones, a
/// name, non-finite values) drops the whole share.
std::optional<core::RemoteLeaderSample> remote_leader_from(const LeaderShareMsg& m,
                                                           const std::string& want_leader,
                                                           std::int64_t receive_ns,
                                                           std::string& why,
                                                           std::string* switch_why = nullptr);

/// A follower daemon's state (<ns>/follower/state) from the loop's view `f` (its tick at
/// `tick_ns`, CLOCK_MONOTONIC), sent at `send_ns`: strings point into `f`; the drones go into
/// `drones` (kept for the write).
void fill_follower_state(FollowerStateMsg& m, const core::FollowerSample& f,
                         std::vector<FollowerDroneMsg>& drones, std::int64_t tick_ns,
                         std::int64_t send_ns, std::int64_t mono_to_real_ns);
/// The follower state from a received message, with its arrival (CLOCK_MONOTONIC ns). nullopt
/// for more than core::kMaxDaemonDrones drones, a name too long or missing, or non-finite
/// numbers; `why` says which (the values are checked again by core::check_followers).
std::optional<core::FollowerSample> follower_state_from(const FollowerStateMsg& m,
                                                        std::int64_t receive_ns, std::string& why);

}  // namespace skein::dds
