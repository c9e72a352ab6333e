// Formation switches across daemons (issue 15, "Several daemons, one formation"). The leader's
// daemon (A) is the authority; each follower daemon (B) acknowledges; the switch starts when all
// have. The records that cross between the daemons and the pure rules on them:
//  - FollowerSample (B -> A, <ns>/follower/state): per B drone its measured leader-frame
//    position (eq. 2: R(psi_L)^T (p_F - p_L) in x/y, the height difference in z), its commanded
//    slot and whether it is active (airborne, tracked, not retired); the id of the switch B
//    holds ready (its ack); and how long B's own form-up still flies (formup_left_s: B takes no
//    switch before it ends, so A refuses one at once instead of waiting for an ack that cannot
//    come); whether its drones hold where they are, its form-up not flown (formup_held: a late
//    join's conflict, a joint form-up dropped; A refuses a switch at once, the same way).
//  - SharedSwitch (A -> B, in <ns>/leader/share): A's ONE plan over every active follower, its
//    own and every follower daemon's (core::plan_switch: the Hungarian assignment, then the
//    transition of core/transition.hpp, min separation checked over all of them: collision-safe
//    across daemons). For each remote drone its whole SlotPath (start, end, delay, duration,
//    bump): the prioritised planner gives paths delays and altitude bumps, so B flies exactly
//    A's paths, sampled with core::sample. `go` and the start as an offset from the share's pose
//    capture time (B turns it into its own clock with remote_sample_time: no shared clock).
//  - The form-up across daemons (after takeoff) rides the same records: A marks its share
//    (SharedSwitch::formup, id 0) from its takeoff on; B, having seen the mark, holds its drones
//    where they are after takeoff and says so (FollowerSample::formup_wait); once every follower
//    daemon waits (formup_ready) A plans ONE form-up over its and their followers (each from
//    where it is, at its slot's height, to its own slot: no assignment, as a daemon's own
//    form-up) and shares it as a SharedSwitch with formup set; B acks and both fly it from the
//    go's start. No ack, no plan, a silent daemon: B holds, A's own followers fly only a plan of
//    their own whose paths clear every follower daemon's reported drones (fixed_clearance).
//  - AckBook: which follower daemons acked which switch id; every one with an active drone
//    acking in its latest fresh state -> go; one that acked and then dropped it (or went stale)
//    -> refused at once; not all within the timeout -> refused, naming the daemon that did not
//    ack. Daemons without an active drone get no paths and need not ack.
// Fixed capacities (the records cross seqlocks and are trivially copyable): kMaxFollowerDaemons
// follower daemons, kMaxDaemonDrones drones each, kMaxSharedDrones remote drones in one switch.
// Pure functions on plain values.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "skein/core/formation.hpp"
#include "skein/core/switch_plan.hpp"
#include "skein/core/transition.hpp"

namespace skein::core {

inline constexpr std::size_t kMaxFollowerDaemons = 8;
inline constexpr std::size_t kMaxDaemonDrones = 16;  // follower drones of one follower daemon
inline constexpr std::size_t kMaxSharedDrones = 32;  // remote drones in one shared switch
inline constexpr std::size_t kDroneNameLen = 32;
inline constexpr double kFollowerTimeout_s = 2.0;  // a follower state older than this is stale
inline constexpr double kAckTimeout_s = 2.0;       // every follower daemon acks within this
inline constexpr double kSwitchLead_s = 0.3;       // the switch starts this long after go
inline constexpr double kMaxGoLate_s = 0.2;  // B drops a go whose start is further in the past
inline constexpr double kMinStartOffset_s = -1.0;  // a shared start offset outside ...
inline constexpr double kMaxStartOffset_s = 5.0;   // ... [-1, 5] s is refused
inline constexpr double kFormupReady_s = 3.0;  // A waits this long for every daemon's formup_wait
inline constexpr double kFormupReadyMax_s = 30.0;  // ... and up to this while they are all fresh
                                                   // and none flies a form-up of its own
inline constexpr double kFormupWait_s = 6.0;       // B alerts when no form-up came within this
inline constexpr double kMaxFormupLeft_s = 600.0;  // a follower state's formup_left_s bound

/// One follower drone of a follower daemon, as it reports it.
struct FollowerDrone {
  char name[kDroneNameLen] = {};
  double lx = 0, ly = 0, dz = 0;  // measured, leader frame (eq. 2), m
  Slot slot;                      // commanded, leader frame
  bool active = false;            // airborne, tracked, not retired
  bool airborne = false;          // in the air, retired or not (a retired one lands where it is)
};

/// A follower daemon's state (B -> A). Trivially copyable.
struct FollowerSample {
  char daemon_id[32] = {};
  std::uint32_t seq = 0;
  std::size_t n = 0;
  FollowerDrone drone[kMaxDaemonDrones] = {};
  std::uint32_t switch_ack = 0;     // the switch B holds ready (0: none)
  bool formup_wait = false;         // B holds its drones for A's joint form-up (none held yet)
  double formup_left_s = 0;         // B's own form-up flies this long still (s; 0: none)
  bool formup_held = false;         // B's drones hold where they are, its form-up not flown
                                    // (a late join's conflict, a joint one dropped): no switch
  std::uint32_t total = 0;          // the daemon's drones (its leader too); drone[]: the first n
  std::int64_t tick_ns = 0;         // B's loop tick of the state (CLOCK_MONOTONIC; B's clock)
  std::int64_t age_at_send_ns = 0;  // B's send time - the state's tick time (B's clock)
  std::int64_t receive_ns = 0;      // A's CLOCK_MONOTONIC arrival; 0 = none received yet
};

/// The sample's time on A's clock (s): arrival minus its age when B sent it. Control-loop safe.
double follower_sample_time(const FollowerSample& s) noexcept;
/// Fresh: received, and follower_sample_time within timeout_s of t. Control-loop safe.
bool follower_fresh(const FollowerSample& s, double t, double timeout_s) noexcept;

/// A's switch as the share carries it (A -> B). Trivially copyable. id 0: no switch.
struct SharedSwitch {
  std::uint32_t id = 0;
  char formation[48] = {};
  std::size_t n = 0;  // remote drones
  char name[kMaxSharedDrones][kDroneNameLen] = {};
  SlotPath path[kMaxSharedDrones] = {};
  double total_duration_s = 0;  // the whole switch (every follower, all daemons)
  bool go = false;              // every follower daemon acked: fly from the start time
  double start_s = 0;           // A's loop: the start on A's clock (s); the bridge sends ...
  double start_offset_s = 0;    // ... the start - the share's pose capture time (s)
  bool formup = false;          // a form-up (B: its drones from where they hold); id 0: A plans one
};

/// Which follower daemons acked switch `id`, asked at `since` (A's clock, s).
struct AckBook {
  std::uint32_t id = 0;  // 0: none pending
  double since = 0;
  std::size_t n = 0;                      // follower daemons
  bool needed[kMaxFollowerDaemons] = {};  // it has an active drone (it gets paths)
  bool acked[kMaxFollowerDaemons] = {};   // it acked once
};
enum class AckVerdict : std::uint8_t { none, waiting, all, timed_out, dropped };

/// Starts a book for switch `id` over the follower daemons of `samples` (samples[k]: daemon k,
/// at most kMaxFollowerDaemons). A daemon none of whose drones is active (landed, holding) gets
/// no paths (add_remote_followers skips it) and is left out of the book: it need not ack (else
/// a landed daemon would block every switch). Control-loop safe.
AckBook open_acks(std::uint32_t id, std::span<const FollowerSample> samples, double t) noexcept;
/// Takes the acks of `samples` (samples[k]: follower daemon k; a sample acks when it is fresh
/// and its switch_ack is book.id) over the needed daemons and says: all (every needed daemon's
/// latest sample is fresh and acks NOW: the go may be given); dropped (a daemon that acked no
/// longer does, or its state went stale: it dropped the switch; `missing` names it); waiting
/// (t - since < timeout_s); else timed_out, `missing` the first daemon that did not ack.
/// Control-loop safe.
AckVerdict take_acks(AckBook& book, std::span<const FollowerSample> samples, double t,
                     double timeout_s, std::size_t* missing) noexcept;

/// The refusal when a follower daemon did not ack in time (`dropped` false):
/// "follower daemon lab-b did not acknowledge switch 3 within 2.0 s: nobody moved", or dropped
/// it after its ack ("follower daemon lab-b dropped switch 3 after its ack: nobody moved");
/// `what` names the switch ("switch", or "form-up" for a shared form-up). Control-loop safe.
void ack_refusal(char* out, std::size_t n, const char* daemon, std::uint32_t id, double timeout_s,
                 bool dropped = false, const char* what = "switch") noexcept;

/// Before A plans: every listed follower daemon `ids[k]` has a fresh sample `samples[k]` whose
/// daemon_id is ids[k], whose drones' values are finite, and that is not flying its own
/// form-up (formup_left_s 0: B holds and acks no switch before its form-up ends, so A would
/// only wait kAckTimeout_s for nothing; a late or slow takeoff makes B's form-up end well after
/// A's) nor holding its drones where they are (formup_held: a late join's conflict, a joint
/// form-up dropped; B acks no switch then, its held drones are off their slots and a switch
/// dropped after its ack would fly them straight to their slots, the way that was refused).
/// False: `why` names the daemon and what is wrong ("follower daemon lab-b is silent (no state
/// for 2.4 s)", "follower daemon lab-b is still forming up (3.2 s left): nobody moved",
/// "follower daemon lab-b holds its drones where they are (its form-up was not flown): no
/// switch: nobody moved").
/// `forming_ok`: a daemon flying its own form-up passes (the leader's daemon's own fallback
/// form-up, planned while B flies one it planned alone, needs B's drones known, not still).
/// Control-loop safe.
bool check_followers(std::span<const FollowerSample> samples, std::span<const std::string> ids,
                     double t, double timeout_s, char* why, std::size_t n,
                     bool forming_ok = false) noexcept;

/// Adds every active drone of every sample to the plan request (after A's own followers):
/// its measured leader-frame position and commanded slot; its drone index is
/// remote_index(base, daemon, drone). `formup`: as FormationSwitch's own form-up, it starts
/// where it is at its slot's height and yaw (lx, ly, slot.dz, slot.dyaw) and goes to its own
/// slot (target[q.n] = its slot: the request has assign false and m = n). False (why): more
/// than kMaxSharedDrones remote drones, or the request is full. Control-loop safe.
inline int remote_index(std::size_t base, std::size_t daemon, std::size_t drone) noexcept {
  return static_cast<int>(base + daemon * kMaxDaemonDrones + drone);
}
bool add_remote_followers(PlanRequest& q, std::span<const FollowerSample> samples, std::size_t base,
                          char* why, std::size_t n, bool formup = false) noexcept;

/// A may plan the joint form-up: every listed follower daemon `ids[k]` has a fresh sample
/// `samples[k]` (follower_fresh within kFollowerTimeout_s) that either reports no drone or
/// waits for it (formup_wait). False: `*missing` the first that does not. Control-loop safe.
bool formup_ready(std::span<const FollowerSample> samples, std::size_t n_ids, double t,
                  std::size_t* missing) noexcept;

/// A's fallback form-up (no joint one): every active drone of every fresh sample (follower_fresh at
/// t within kFollowerTimeout_s) as two fixed points of the request (core::PlanRequest::fixed): its
/// reported position, then its commanded slot (at most kMaxFixedPoints). Control-loop safe.
void add_fixed_followers(PlanRequest& q, std::span<const FollowerSample> samples,
                         double t) noexcept;
/// The fixed point k that add_fixed_followers() wrote: its drone's name and its daemon's id,
/// and whether it is the drone's position (else its commanded slot). False: no such point.
/// Control-loop safe.
bool fixed_point_of(std::span<const FollowerSample> samples, double t, std::size_t k,
                    const char** drone, const char** daemon, bool* position) noexcept;

/// The remote drones' paths of A's plan `p` (drone index >= base, see remote_index) into `sw`
/// (id, formation name, names from `samples`, paths, total duration; go false). Control-loop
/// safe.
void share_plan(const PlanResult& p, std::span<const FollowerSample> samples, std::size_t base,
                std::uint32_t id, const char* formation, SharedSwitch& sw) noexcept;

/// B checks a received switch: values finite, durations > 0, bump ramps in (0, 0.5], total
/// duration >= every path's end, start_offset_s in [kMinStartOffset_s, kMaxStartOffset_s], names
/// unique, and every active drone of B (names[i] with active[i]) named. False: `why` says what is
/// wrong. Control-loop safe.
bool check_shared_switch(const SharedSwitch& sw, std::span<const std::string> names,
                         std::span<const bool> active, char* why, std::size_t n) noexcept;

/// B's part of a checked switch as its PlanResult: the drones of B it names (index in `names`),
/// their paths, the switch's total duration, feasible, op_id = id, formation = -1 (the caller
/// sets its own index). Control-loop safe.
void plan_from_shared(const SharedSwitch& sw, std::span<const std::string> names,
                      PlanResult& out) noexcept;

}  // namespace skein::core
