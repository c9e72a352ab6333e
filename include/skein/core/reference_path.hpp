// The external leader reference as a timed path (issue 15): a nav_msgs/Path received on
// <ns>/leader/path, converted by the DDS bridge into a ReferencePath (fixed capacity, trivially
// copyable: it crosses into the loop through an rt::Seqlock) and sampled by the loop at its own
// time into the same core::ReferenceSample a PoseStamped gives, so every rule of
// external_reference.hpp is the same (geofence clamp, speed limit, staleness -> hold -> land).
//
// Semantics:
//  - Each pose's header.stamp is when the leader should be there (ROS time: the realtime clock).
//    The bridge moves the stamps onto CLOCK_MONOTONIC at arrival (t_ns = stamp - (realtime -
//    monotonic)), the loop's clock; the record holds only monotonic times.
//  - A pose with a zero stamp is refused (the whole Path): a Path here is a schedule, and one
//    without times has none. Spacing the poses by a configured speed instead would make the
//    daemon a second trajectory generator with a speed nobody sent; the speed limit would still
//    hold, but the timing (and so the staleness rule) would be invented. Refused, with the
//    reason counted and logged.
//  - Stamps strictly increase (unsorted or duplicate -> refused); every number finite; at most
//    kMaxPathPoses poses (more -> refused); at least one. validate_path() says what is wrong.
//  - Sampling at time t (sample_path):
//      t <= t_0            p(t) = p_0, yaw_0                          (go there and wait)
//      t_k <= t < t_k+1    a = (t - t_k) / (t_k+1 - t_k)
//                          p(t) = p_k + a (p_k+1 - p_k)               (linear)
//                          yaw(t) = wrap(yaw_k + a wrap(yaw_k+1 - yaw_k))  (shortest arc)
//      t >= t_n-1          p(t) = p_n-1, yaw_n-1
//    The sample's receive_ns (what the staleness rule counts from) is min(t, t_n-1): a path is
//    fresh while it still has a future; once its last stamp is past, its age grows from that
//    stamp, and reference_timeout_s later the fleet holds, then lands (as a silent publisher).
//  - The latest reference wins (choose_reference): a new Path replaces the old one, a
//    PoseStamped received after a Path replaces it, and a Path after a PoseStamped replaces that.
//  - Frame: like PoseStamped's, "world" or empty (the Path's header and every pose's).
// Pure functions on plain values; control-loop safe (no allocation, no clock).
#pragma once

#include <cstddef>
#include <cstdint>

#include "skein/core/external_reference.hpp"

namespace skein::core {

inline constexpr std::size_t kMaxPathPoses = 256;

struct PathPose {
  double x = 0, y = 0, z = 0;  // world (Z-up), m
  double yaw = 0;              // rad
  std::int64_t t_ns = 0;       // when the leader should be here (CLOCK_MONOTONIC)
};

/// One Path as it crosses into the loop (rt::Seqlock payload). Trivially copyable.
struct ReferencePath {
  std::uint32_t count = 0;      // poses in use; 0 = none received yet
  std::uint32_t seq = 0;        // bumped by the writer for every Path
  std::int64_t receive_ns = 0;  // CLOCK_MONOTONIC arrival
  PathPose poses[kMaxPathPoses] = {};
};

/// What is wrong with a path, or nullptr when it can be flown: no poses, more than
/// kMaxPathPoses, a non-finite number, stamps not strictly increasing. Control-loop safe.
const char* validate_path(const ReferencePath& p) noexcept;

/// The path sampled at `now_ns` (CLOCK_MONOTONIC), by the rule in the header comment. A path
/// with no poses (or one validate_path refuses): ReferenceSample{} (receive_ns 0: none).
/// Control-loop safe.
ReferenceSample sample_path(const ReferencePath& p, std::int64_t now_ns) noexcept;

/// The reference the loop flies: the path sampled at now_ns when it was received at or after
/// the latest PoseStamped sample (`pose`), else `pose`. `path` may be null (no path reader).
/// Control-loop safe.
ReferenceSample choose_reference(const ReferenceSample& pose, const ReferencePath* path,
                                 std::int64_t now_ns) noexcept;

}  // namespace skein::core
