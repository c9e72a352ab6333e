// The external leader reference (issue 15): a pose set-point for the leader that comes from
// outside the daemon (a ROS node publishing geometry_msgs/PoseStamped over DDS), selected with
// `skeinctl trajectory external`. It flies under the same supervisor rules as a built-in
// trajectory:
//  - geofence: the reference is clamped into the geofence box, inset by kReferenceFenceMargin_m
//    (a built-in trajectory is checked against the fence by the config; an external one can only
//    be clamped as it comes);
//  - speed limit: the leader's target moves towards the clamped reference by at most
//    max_speed_mps * dt per tick (safety.max_speed_mps, the limit the config holds every
//    trajectory's speed to), so a jump in the reference becomes a ramp;
//  - staleness: a reference older than reference_timeout_s (or none at all) is a lost leader,
//    exactly like the leader's mocap loss: the fleet holds, and lands when it stays lost for as
//    long as a mocap loss would land it (leader_land_timeout_s - leader_hold_timeout_s more).
//    reference_age() says how old it is; leader_age() folds it into the leader's mocap age the
//    supervisor's leader-lost rules read (core/supervisor.hpp, rule 5).
// Pure functions on plain values; control-loop safe.
#pragma once

#include <cstdint>

#include "skein/core/formation_law.hpp"
#include "skein/core/geometry.hpp"

namespace skein::core {

/// One reference sample as it crosses into the loop (rt::Seqlock payload). Trivially copyable.
struct ReferenceSample {
  double x = 0, y = 0, z = 0;   // world (Z-up), m
  double yaw = 0;               // rad
  std::int64_t receive_ns = 0;  // CLOCK_MONOTONIC arrival; 0 = none received yet
  std::uint32_t seq = 0;        // bumped by the writer for every sample
};

/// How far inside the geofence box a reference is clamped (m).
inline constexpr double kReferenceFenceMargin_m = 0.1;

struct ReferenceLimits {
  Vec3 geofence_min = Vec3(-3, -3, 0);
  Vec3 geofence_max = Vec3(3, 3, 2.5);
  double max_speed_mps = 3.0;
};

/// The reference's age at t (s): since its last sample, or since `since_s` (when the external
/// reference was selected or the fleet started flying on it) if that is later. No sample at all
/// counts from since_s. Control-loop safe.
double reference_age(const ReferenceSample& r, double since_s, double t) noexcept;

/// The leader's age for the leader-lost rules: the larger of its mocap age and the reference's
/// age shifted so that reference_timeout_s lines up with leader_hold_timeout_s (so the hold and
/// the land come after the same grace as a mocap loss). `reference_age_s` < 0: no external
/// reference (the mocap age alone). Control-loop safe.
double leader_age(double mocap_age_s, double reference_age_s, double reference_timeout_s,
                  double leader_hold_timeout_s) noexcept;

/// The reference clamped into the geofence box inset by kReferenceFenceMargin_m. Control-loop
/// safe.
Vec3 clamp_to_fence(const Vec3& p, const ReferenceLimits& lim) noexcept;

/// The leader's target this tick: from `prev` (last tick's target position) towards the clamped
/// reference by at most max_speed_mps * dt, with the reference's yaw and the step's velocity as
/// feed-forward. No sample yet (receive_ns 0) or a non-finite one: `prev` and `prev_yaw`, at
/// rest. Control-loop safe.
Target reference_target(const ReferenceSample& r, const Vec3& prev, double prev_yaw, double dt,
                        const ReferenceLimits& lim) noexcept;

}  // namespace skein::core
