// The leader's way to its trajectory's start after a form-up across daemons that was not flown
// jointly (issue 15, "Slot assignment stays collision-safe across daemons"). The leader's daemon
// (A) holds its leader where it took off while the joint form-up is pending
// (ControlStep::advance_leader_hold). When the wait ends without the joint form-up flown (A's
// followers formed up alone, or hold: a follower daemon silent, not waiting past
// kFormupReadyMax_s, no ack), the follower daemons' drones do not fly with A's leader: one still
// taking off climbs where it stands, one of a silent daemon hovers, then lands, where it is
// (world). The leader's way, a straight line from where it is (a) to its start (b), is then
// checked against each of them as A last heard of them (the follower state: leader frame,
// x_w = a + R(psi_L) (lx, ly)), as vertical columns (a drone climbing or landing moves in z
// only; a stale dz says nothing): in x, y only, with core::check_join (the least distance of the
// segment a -> b to each point), under min_separation_m -> not clear, the closest one named.
// Which drones count:
//  - every active drone (FollowerDrone::active) of every follower daemon heard at least once,
//    fresh or not, and every one still in the air though not active (airborne: a retired drone,
//    a takeoff that timed out, lands where it is; an untracked one, where it was last measured);
//  - except those of a fresh daemon that waits for the joint form-up (formup_wait) or holds its
//    drones where they are (formup_held: a form-up dropped): it holds them in A's leader frame
//    (FormationSwitch formup_held), they move with the leader;
//  - and except those of a daemon silent for more than kSilentDown_s: its drones are down by
//    then. B deaf to A lands them on its own rules (its share stale: hold after
//    leader_hold_timeout_s, land after leader_land_timeout_s); B dead sends no command and the
//    Tello lands on its own 15 s after the last one (reference/tello-sdk.md); a landing from the
//    geofence's top at 0.5 m/s takes a few seconds more. So A's leader may go kSilentDown_s
//    after B's last state, or before that once its way clears B's drones where last heard.
// A fresh daemon neither waiting nor holding is taking off (or flies a form-up of its own): its
// drones count.
// Pure functions on plain values.
#pragma once

#include <cstddef>
#include <span>

#include "skein/core/cross_switch.hpp"
#include "skein/core/geometry.hpp"

namespace skein::core {

inline constexpr double kSilentDown_s = 25.0;  // a follower daemon silent this long: down

/// The closest follower daemon drone to the leader's way.
struct LeaderWay {
  bool clear = true;
  bool named = false;      // not clear because of drone `drone` of sample `daemon` (else: NaN way)
  double distance_m = 0;   // the least x, y distance of the way to a counted drone (+inf: none)
  std::size_t daemon = 0;  // the closest one's sample index (not clear only)
  std::size_t drone = 0;   // ... and its drone index in it
  double age_s = 0;        // how old that sample is (t - follower_sample_time)
};

/// The leader's way from `from` to `to` (world, m; yaw psi_L of the leader frame the samples'
/// positions are in) against the follower daemons' drones of `samples` that count (see above)
/// at `t` (A's clock, s). A non-finite value (way or drone) is a conflict (distance NaN).
/// Control-loop safe.
LeaderWay check_leader_way(const Vec3& from, const Vec3& to, double yaw,
                           std::span<const FollowerSample> samples, double t,
                           double min_separation_m) noexcept;

}  // namespace skein::core
