// How Skein's DDS topics are named, and the Cyclone configuration skeind hands its domain
// (issue 15). Pure string functions, no Cyclone here (unit-tested in tests/dds).
//   ROS topic `/a/b` is the DDS topic `rt/a/b` (rmw_cyclonedds); a ROS type `pkg/msg/Name` is the
//   DDS type `pkg::msg::dds_::Name_` (idl/skein_ros.idl gives exactly those names).
//   Per drone, under the namespace (dds.namespace, default /skein):
//     <ns>/<drone>/pose       geometry_msgs/PoseStamped  (mocap, stamped with its capture time)
//     <ns>/<drone>/setpoint   geometry_msgs/PoseStamped  (the law's desired pose)
//     <ns>/<drone>/battery    sensor_msgs/BatteryState
//   /tf                       tf2_msgs/TFMessage         (world -> each drone)
//   <ns>/status               skein_msgs/FleetStatus
//   <ns>/leader/reference     geometry_msgs/PoseStamped  (subscribed: trajectory "external")
//   <ns>/leader/path          nav_msgs/Path              (subscribed: trajectory "external",
//                                                         a timed reference: reference_path.hpp)
//   <ns>/leader/share         skein_msgs/LeaderShare     (several daemons: the leader's daemon)
//   <ns>/follower/state       skein_msgs/FollowerState   (several daemons: each follower daemon)
// Not control-loop safe (allocates).
#pragma once

#include <string>
#include <string_view>

#include "skein/core/cross_switch.hpp"
#include "skein/dds/options.hpp"

namespace skein::dds {

/// Whether a thread name is one of Cyclone DDS 0.10's own threads (its config's
/// Domain/Threads/Thread[@Name] list): "gc", "lease", "fsm", "recv" and "recv..." (recvUC, recvMC,
/// the per-socket ones), "tev" and "tev.<channel>", "dq.<channel>" (dq.builtins, dq.user, ...),
/// "xmit.<channel>". The bridge gives those its nice (bridge.cpp).
bool cyclone_thread_name(std::string_view name) noexcept;

/// The DDS topic of a ROS topic: "/skein/uav1/pose" -> "rt/skein/uav1/pose".
std::string dds_topic(std::string_view ros_topic);
/// A drone's ROS topic: ("/skein", "uav1", "pose") -> "/skein/uav1/pose".
std::string drone_topic(std::string_view ns, std::string_view drone, std::string_view leaf);
/// A fleet-wide ROS topic: ("/skein", "leader/reference") -> "/skein/leader/reference".
std::string fleet_topic(std::string_view ns, std::string_view leaf);
/// The DDS type name of a ROS type: "geometry_msgs/msg/PoseStamped" ->
/// "geometry_msgs::msg::dds_::PoseStamped_".
std::string dds_type(std::string_view ros_type);

inline constexpr const char* kWorldFrame = "world";  // frame_id of every published pose
inline constexpr const char* kTfTopic = "/tf";
/// History depth of the <ns>/follower/state reader. FollowerState_ has no key (keyless types
/// are what ROS's rmw matches), so all follower daemons share one instance: keep-last 1 would
/// let one daemon's state overwrite another's. Four samples per follower daemon.
inline constexpr std::size_t kFollowerStateDepth = 4 * core::kMaxFollowerDaemons;

/// The Cyclone configuration for dds_create_domain: `env_uri` (CYCLONEDDS_URI; may be null or
/// empty) first, unchanged, then Skein's fragment: dds.peers (multicast off, participant index
/// auto, each peer) and dds.interface (only without CYCLONEDDS_URI: the lab's file chooses the
/// interfaces when it is set), and always one receive thread (Internal/MultipleReceiveThreads
/// false: the teardown then needs no packet to its own port, which a DDS traffic cut drops; it
/// comes after CYCLONEDDS_URI, so it wins over the lab's file). Never empty. Addresses and
/// interface names are validated by the config.
std::string cyclone_config(const DdsOptions& o, const char* env_uri);

}  // namespace skein::dds
