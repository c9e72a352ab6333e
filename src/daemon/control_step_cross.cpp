// The per-tick step's part across daemons (see control_step.hpp): a follower daemon following
// the remote leader's fleet and switches, the leader's daemon's acks, and the form-up planned
// jointly over every daemon's followers (core/cross_switch.hpp, core/join_clearance.hpp).
#include "skein/daemon/control_step.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

#include "skein/core/frames.hpp"
#include "skein/core/join_clearance.hpp"
#include "skein/core/leader_way.hpp"
#include "skein/core/trajectory.hpp"
#include "skein/daemon/operator_commands.hpp"

namespace skein::daemon {

using core::DroneMode;
using core::FleetState;

// This fleet follows the remote leader's (core::follow_fleet) while its share is fresh: A takes
// off -> a start here (in A's formation when this config has it); A lands -> a land here. A
// start while A's leader is up already (core::follow_start in_flight: this daemon started late)
// joins in flight: the leader counts as up, this fleet's drones take off where they stand and
// form up on it. A fleet landed for a lost leader does not rejoin that flight on its own
// (core::rejoin_latch). Control-loop safe.
void ControlStep::follow_remote(double t, Outputs& out) noexcept {
  const bool fresh = remote_fresh(t);
  const bool was_latched = no_rejoin_;
  no_rejoin_ =
      core::rejoin_latch(no_rejoin_, remote_sample_.fleet, fresh, sup_.state(), sup_.hold_reason());
  const core::FollowFleet f = core::follow_fleet(remote_sample_.fleet, sup_.state(), fresh);
  if (f == core::FollowFleet::none) return;
  if (f == core::FollowFleet::start && no_rejoin_) {
    if (!was_latched || t - last_follow_refusal_ >= 10.0) {  // every 10 s while it lasts
      last_follow_refusal_ = t;
      event(out, -1, "remote",
            "the remote leader's share is back: no rejoin after a lost leader (until it lands)");
    }
    return;
  }
  const core::FollowStart join =
      core::follow_start(remote_sample_.fleet, remote_sample_.flight, sup_.state(), fresh);
  if (f == core::FollowFleet::start && join == core::FollowStart::none) return;
  core::Command c;
  c.kind = f == core::FollowFleet::start ? core::CommandKind::start : core::CommandKind::land;
  char why[160] = {};
  if (!sup_.check(c, why)) {
    if (t - last_follow_refusal_ >= 1.0) {  // once a second while it lasts
      last_follow_refusal_ = t;
      char text[104];
      std::snprintf(text, sizeof text, "remote leader %s: %.70s",
                    core::to_string(remote_sample_.fleet), why);
      event(out, -1, "remote", text);
    }
    return;
  }
  sup_.apply(c, t);
  char text[104];
  if (c.kind == core::CommandKind::start) {
    const bool in_flight = join == core::FollowStart::in_flight && sup_.leader_already_up(t);
    const int f_idx = find_formation(*cfg_, remote_sample_.formation);
    begin_flight(f_idx >= 0 ? f_idx : std::max(0, find_formation(*cfg_, "")));
    std::snprintf(text, sizeof text, "the remote leader %.40s %s: start (formation %.40s)",
                  cfg_->leader.c_str(), in_flight ? "is up: joining in flight" : "took off",
                  cfg_->formations.empty()
                      ? ""
                      : cfg_->formations[static_cast<std::size_t>(formation_)].name.c_str());
  } else {
    std::snprintf(text, sizeof text, "the remote leader's fleet is %s: land",
                  core::to_string(remote_sample_.fleet));
  }
  event(out, -1, "remote", text);
}

// The leader's daemon's fallback form-up (no joint one: core/cross_switch.hpp), its own
// followers' plan checked against the follower daemons' followers (their reported positions and
// commanded slots, fixed points): true when every path clears them by the min separation; else
// the conflict is reported (an event "formup", the status alert) and false: its followers hold.
// Control-loop safe.
bool ControlStep::check_formup(double t, Outputs& out) noexcept {
  const PlanResult& p = fs_.result();
  if (p.conflict_path < 0 || p.conflict_point < 0) return true;
  const char* drone = "?";
  const char* daemon = "?";
  bool position = true;
  core::fixed_point_of(std::span(followers_.data(), n_followers_), t,
                       static_cast<std::size_t>(p.conflict_point), &drone, &daemon, &position);
  const int own = p.drone[static_cast<std::size_t>(p.conflict_path)];
  // The clearance in cm, bounded: a %.2f of any double could not be bounded in the buffer.
  const long cm = std::lround(std::clamp(p.fixed_clearance_m, 0.0, 999.0) * 100.0);
  char text[192];
  std::snprintf(text, sizeof text,
                "form-up conflict: %.20s passes %ld.%02ld m from %.20s's %.20s (%s): holding",
                drone_name(own), cm / 100, cm % 100, daemon, drone,
                position ? "where it is" : "its slot");
  event(out, own, "formup", text);
  set_field(alert_, text);
  return false;
}

// The leader's daemon: a held switch starts when every follower daemon acked it (kSwitchLead_s
// ahead, so that the go reaches them first: at the go tick every needed daemon's latest fresh
// state still acks it, core::take_acks), or is refused (no ack within kAckTimeout_s, a daemon
// dropped it after its ack, the fleet left flying). Follower daemons without an active drone are
// not asked (core::open_acks). A switch flown or refused is withdrawn from the share. Control-loop
// safe.
void ControlStep::advance_acks(double t, Outputs& out) noexcept {
  if (shared_.go && !fs_.switch_flying() && fs_.phase() != FormationSwitch::Phase::formup_flying)
    shared_ = core::SharedSwitch{};  // flown: withdrawn
  if (acks_.id == 0) return;
  if (xf_ == CrossFormup::acking) return advance_formup_acks(t, out);
  if (fs_.phase() != FormationSwitch::Phase::switch_held)
    return withdraw_switch(out, 0, nullptr);  // a new mission reset the phase
  if (sup_.state() != FleetState::flying)
    return withdraw_switch(out, ack_op_,
                           "the fleet left flying before every follower daemon acked");
  std::size_t missing = 0;
  const core::AckVerdict v = core::take_acks(acks_, std::span(followers_.data(), n_followers_), t,
                                             core::kAckTimeout_s, &missing);
  if (v == core::AckVerdict::waiting) return;
  if (v == core::AckVerdict::timed_out || v == core::AckVerdict::dropped) {
    char why[160];
    const auto& ids = cfg_->dds.follower_daemons;
    core::ack_refusal(why, sizeof why, missing < ids.size() ? ids[missing].c_str() : "?", acks_.id,
                      core::kAckTimeout_s, v == core::AckVerdict::dropped);
    return withdraw_switch(out, ack_op_, why);
  }
  const PlanResult& p = fs_.result();
  core::Command c;
  c.kind = core::CommandKind::formation;
  c.switch_duration_s = p.total_duration_s + core::kSwitchLead_s;
  char why[160];
  if (!sup_.check(c, why)) return withdraw_switch(out, ack_op_, why);
  sup_.apply(c, t);
  shared_.go = true;
  shared_.start_s = t + core::kSwitchLead_s;
  acks_ = core::AckBook{};
  fs_.begin_switch(shared_.start_s);
  const PlanResult& f = fs_.plan();
  char msg[160];
  std::snprintf(msg, sizeof msg, "switching to %s across %zu daemons: %d ms, min separation %d mm",
                cfg_->formations[static_cast<std::size_t>(f.formation)].name.c_str(),
                cfg_->dds.follower_daemons.size() + 1, static_cast<int>(f.total_duration_s * 1000),
                static_cast<int>(f.min_separation_m * 1000));
  reply(out, ack_op_, true, msg);
}

// The held switch dropped (nobody moves), the operator's request refused (`op` 0: no reply).
// Control-loop safe.
void ControlStep::withdraw_switch(Outputs& out, std::uint64_t op, const char* why) noexcept {
  if (fs_.phase() == FormationSwitch::Phase::switch_held) fs_.abandon_switch();
  acks_ = core::AckBook{};
  shared_ = core::SharedSwitch{};
  if (op != 0) reply(out, op, false, why);
}

// The remote leader's share is not stale (leader_hold_timeout_s). Control-loop safe.
bool ControlStep::remote_fresh(double t) const noexcept {
  return remote_sample_.receive_ns > 0 &&
         t - core::remote_sample_time(remote_sample_) <= cfg_->safety.leader_hold_timeout_s;
}

// A follower daemon: the leader daemon's shared switch. A new one, while this fleet flies and
// no switch of its own is on, is checked (core::check_shared_switch), held and acked; its go
// starts it at its start time (on this daemon's clock: core::shared_start_time); withdrawn (or
// the share stale) before the go, it is dropped; a go whose start is more than
// core::kMaxGoLate_s in the past (flown, the drones would jump along their paths) or whose start
// offset is outside [kMinStartOffset_s, kMaxStartOffset_s] is dropped too, with an event. A
// switch id refused, dropped or flown is not held again, unless the share's seq went backwards
// (A restarted: its ids start from 1 again). While this daemon's own form-up flies no switch is
// held (an event says so once per id; the follower state's formup_left_s tells A, which refuses
// it at once: core::check_followers). Control-loop safe.
void ControlStep::follow_switch(double t, Outputs& out) noexcept {
  const core::SharedSwitch& sw = remote_sample_.sw;
  const bool fresh = remote_fresh(t);
  char text[104];
  // The share's seq went backwards: A restarted and numbers its switches from 1 again.
  if (remote_sample_.seq < share_seq_) done_id_ = 0;
  share_seq_ = remote_sample_.seq;
  const FleetState st = sup_.state();
  if (fresh && sw.formup && (st == FleetState::taking_off || st == FleetState::forming))
    formup_mark_ = true;  // the leader's daemon plans this flight's form-up
  if (fs_.phase() == FormationSwitch::Phase::formup_held) return follow_formup(t, out);
  if (held_id_ != 0 && fs_.phase() == FormationSwitch::Phase::switch_held) {
    if (!fresh || sw.id != held_id_ || sup_.state() != FleetState::flying) {
      fs_.abandon_switch();
      std::snprintf(text, sizeof text, "switch %u dropped: %s", static_cast<unsigned>(held_id_),
                    !fresh              ? "the share is stale"
                    : sw.id != held_id_ ? "withdrawn by the leader's daemon"
                                        : "the fleet left flying");
      event(out, -1, "switch", text);
      done_id_ = held_id_;
      held_id_ = 0;
    } else if (sw.go) {
      const double start = core::shared_start_time(remote_sample_);
      const double off = sw.start_offset_s;
      // Flown now, a start in the past would make B jump along its paths.
      if (start < t - core::kMaxGoLate_s || off < core::kMinStartOffset_s ||
          off > core::kMaxStartOffset_s) {
        fs_.abandon_switch();
        if (start < t - core::kMaxGoLate_s)
          std::snprintf(text, sizeof text, "switch %u dropped: its go came %.2f s after its start",
                        static_cast<unsigned>(held_id_), t - start);
        else
          std::snprintf(text, sizeof text,
                        "switch %u dropped: start offset %.2f s outside [%.1f, %.1f] s",
                        static_cast<unsigned>(held_id_), off, core::kMinStartOffset_s,
                        core::kMaxStartOffset_s);
        event(out, -1, "switch", text);
        done_id_ = held_id_;
        held_id_ = 0;
        return;
      }
      core::Command c;
      c.kind = core::CommandKind::formation;
      c.switch_duration_s = fs_.result().total_duration_s + std::max(0.0, start - t);
      char why[160];
      if (!sup_.check(c, why)) {
        fs_.abandon_switch();
        std::snprintf(text, sizeof text, "switch %u not flown: %.70s",
                      static_cast<unsigned>(held_id_), why);
        event(out, -1, "switch", text);
        done_id_ = held_id_;
        held_id_ = 0;
        return;
      }
      sup_.apply(c, t);
      fs_.begin_switch(start);
      std::snprintf(text, sizeof text, "switch %u to %.40s: flown with the leader's daemon",
                    static_cast<unsigned>(held_id_), sw.formation);
      event(out, -1, "switch", text);
    }
    return;
  }
  if (held_id_ != 0 && !fs_.switch_flying() &&
      fs_.phase() != FormationSwitch::Phase::formup_flying) {  // flown (or reset): not again
    done_id_ = held_id_;
    held_id_ = 0;
  }
  if (held_id_ != 0 || !fresh || sw.id == 0 || sw.id == done_id_ || sw.formup) return;
  if (fs_.phase() != FormationSwitch::Phase::idle || sup_.state() != FleetState::flying) {
    const double left = fs_.formup_left(t);
    if (left > 0 && waited_id_ != sw.id) {  // said once: A refuses it (the state carries it)
      waited_id_ = sw.id;
      const long ds = std::lround(std::min(left, core::kMaxFormupLeft_s) * 10.0);  // bounded
      std::snprintf(text, sizeof text,
                    "switch %u not held: this daemon's form-up flies %ld.%ld s more",
                    static_cast<unsigned>(sw.id), ds / 10, ds % 10);
      event(out, -1, "switch", text);
    }
    return;
  }
  for (std::size_t i = 0; i < n_; ++i) active_[i] = follower_active(i);
  char why[160];
  if (!core::check_shared_switch(sw, own_names_, std::span<const bool>(active_.get(), n_), why,
                                 sizeof why)) {
    done_id_ = sw.id;
    std::snprintf(text, sizeof text, "switch refused: %.80s", why);
    event(out, -1, "switch", text);
    return;
  }
  PlanResult& p = fs_.hold_buffer();
  core::plan_from_shared(sw, own_names_, p);
  p.formation = find_formation(*cfg_, sw.formation);
  fs_.hold();
  held_id_ = sw.id;
  std::snprintf(text, sizeof text, "switch %u to %.40s held: acknowledged (%zu drones here)",
                static_cast<unsigned>(held_id_), sw.formation, p.n);
  event(out, -1, "switch", text);
}

// A follower daemon's drone i takes part in a switch: airborne, tracked, not retired, and the
// remote leader tracked (its leader-frame position means something). Control-loop safe.
bool ControlStep::follower_active(std::size_t i) const noexcept {
  const auto& d = sup_.drone(i);
  return d.airborne && d.tracked && !d.retired && sup_.drone(leader_).tracked;
}

// A follower daemon's state for the leader's daemon: per drone its leader-frame position (eq. 2,
// as FormationSwitch plans with), its commanded slot, active; the switch it holds; its own
// form-up's time left; whether its drones hold where they are (formup_held); its drone count. The
// leader's daemon fills it too: its own followers (its leader not active), which its share carries.
// Control-loop safe.
void ControlStep::fill_follower_state(Outputs& out) const noexcept {
  core::FollowerSample& f = out.follower;
  std::snprintf(f.daemon_id, sizeof f.daemon_id, "%s", cfg_->dds.daemon_id.c_str());
  f.seq = tick_;
  f.tick_ns = now_ns_;  // the bridge sends age_at_send = its send time - this
  f.n = std::min(n_, core::kMaxDaemonDrones);
  f.switch_ack = held_id_;
  f.formup_wait =
      formup_wait_ && held_id_ == 0 && fs_.phase() == FormationSwitch::Phase::formup_held;
  f.formup_left_s = std::min(fs_.formup_left(last_t_), core::kMaxFormupLeft_s);
  // Its drones hold where they are, no joint form-up awaited: it takes no switch (A refuses one).
  f.formup_held = remote_ && !formup_wait_ && fs_.phase() == FormationSwitch::Phase::formup_held;
  f.total = static_cast<std::uint32_t>(n_);
  const auto& L = sup_.drone(leader_);
  const core::Pose leader{L.position, core::quat_from_yaw(L.yaw), L.yaw};
  for (std::size_t i = 0; i < f.n; ++i) {
    const auto& d = sup_.drone(i);
    core::FollowerDrone& o = f.drone[i];
    std::snprintf(o.name, sizeof o.name, "%s", own_names_[i].c_str());
    const core::Vec3 l = core::to_leader_frame(leader, d.position);
    o.lx = l.x();
    o.ly = l.y();
    o.dz = l.z();
    o.slot = cur_slot_[i];
    o.active = i != leader_ && follower_active(i);  // a leader's daemon's leader: not one
    o.airborne = i != leader_ && d.airborne;        // retired or not (the leader's way counts it)
  }
}

// ---- The form-up across daemons (core/cross_switch.hpp) ----

// The follower daemons' latest states in the listed order (never received: none, not fresh).
std::span<const core::FollowerSample> ControlStep::listed_followers() const noexcept {
  return std::span(followers_.data(),
                   std::min(cfg_->dds.follower_daemons.size(), followers_.size()));
}

// The leader's daemon, its fleet taking_off -> forming: its followers hold where they took off
// while it waits (kFormupReady_s; up to kFormupReadyMax_s while they come) for every follower
// daemon to hold its drones for the joint form-up (the share's mark since the takeoff told them).
// Control-loop safe.
void ControlStep::begin_cross_formup(double t, Outputs& out) noexcept {
  fs_.hold_formup(sup_, leader_, cur_slot_);
  const auto& L = sup_.drone(leader_);
  lead_hold_ = true;  // where it took off, at its takeoff height: advance_leader_hold
  lead_at_ = L.position;
  lead_yaw_ = L.yaw;
  xf_ = CrossFormup::ready_wait;
  xf_since_ = t;
  joint_flown_ = false;
  way_held_ = false;
  acks_ = core::AckBook{};
  shared_ = core::SharedSwitch{};
  shared_.formup = true;
  event(out, -1, "formup", "holding for the follower daemons: one form-up for all of them");
}

// The leader's daemon's leader while a form-up across daemons is pending (from its fleet's
// `forming` until the form-up is flown, dropped to A's own plan included, or held): it waits
// where it took off (lead_at_, at its takeoff height) instead of flying to its trajectory's
// start, and the fleet stays `forming` (the supervisor's trajectory command, applied each tick,
// keeps the trajectory clock at 0: no trajectory acceleration is shared meanwhile). So the
// leader frame stands still in the world while A's followers hold in it and B's drones still
// climb where they stand (world): the starts the joint plan takes are where everyone is. Then
// the forming is restarted once (form_up_s to fly to its start, as after a takeoff); the
// followers go with it in its frame, each in its slot or, held (CrossFormup::held: everyone
// holds where they took off, in the leader frame), as a rigid body: the leader's move changes
// no distance between them. No follower daemon listed (cross_ false): never. Control-loop safe.
// Released without the joint form-up flown (A's followers formed up alone, or hold), the
// leader goes only once its way to its start clears the follower daemons' drones as last heard
// (leader_way_clear); meanwhile it waits on, with the alert. Control-loop safe.
void ControlStep::advance_leader_hold(double t, Outputs& out) noexcept {
  if (!lead_hold_) return;
  const FleetState st = sup_.state();
  const bool over = xf_ == CrossFormup::none || xf_ == CrossFormup::held;
  if (over && (st != FleetState::forming || joint_flown_ || leader_way_clear(t, out))) {
    lead_hold_ = false;
    if (st == FleetState::forming)
      event(out, -1, "formup",
            xf_ == CrossFormup::held
                ? "the leader goes on to its trajectory's start: the followers hold in its frame"
                : "the form-up flown: the leader goes on to its trajectory's start");
  }
  if (st != FleetState::forming) return;
  core::Command c;
  c.kind = core::CommandKind::trajectory;  // forming from now: the clock stays 0
  sup_.apply(c, t);
}

// The leader's start: its trajectory's point at time 0, or the external reference (none
// received, or no trajectory: false, it has no way to check). Control-loop safe.
bool ControlStep::leader_start(core::Vec3& at) const noexcept {
  if (trajectory_ == kExternalTrajectory) {
    if (ref_.receive_ns <= 0) return false;
    at = core::Vec3(ref_.x, ref_.y, ref_.z);
    return true;
  }
  if (trajectory_ < 0 || static_cast<std::size_t>(trajectory_) >= cfg_->trajectories.size())
    return false;
  at = core::sample(cfg_->trajectories[static_cast<std::size_t>(trajectory_)], 0.0).position;
  return true;
}

// The leader's way from where it is to its start against the follower daemons' drones that do
// not fly with it (core::check_leader_way, min separation): not clear -> false, the status alert
// "the leader uav1 holds: its way to its start passes 0.31 m from lab-b's uav3 (heard 4.2 s ago,
// min 0.50 m)" and, when the hold begins, an event "formup"; clear after a hold -> an event.
// Control-loop safe.
bool ControlStep::leader_way_clear(double t, Outputs& out) noexcept {
  core::Vec3 to;
  const auto& L = sup_.drone(leader_);
  core::LeaderWay w;
  if (leader_start(to))
    w = core::check_leader_way(L.position, to, L.yaw, listed_followers(), t,
                               cfg_->safety.min_separation_m);
  char text[192];
  if (w.clear) {
    if (way_held_) {
      way_held_ = false;
      std::memcpy(alert_, way_saved_, sizeof alert_);  // the alert before the hold
      std::snprintf(text, sizeof text,
                    "the leader %.20s's way to its start is clear of the follower daemons' drones",
                    cfg_->leader.c_str());
      event(out, -1, "formup", text);
    }
    return true;
  }
  const auto& ids = cfg_->dds.follower_daemons;
  if (!w.named) {
    std::snprintf(text, sizeof text,
                  "leader %.20s holds: its way to its start is unknown (non-finite)",
                  cfg_->leader.c_str());
  } else {
    const core::FollowerSample& f = listed_followers()[w.daemon];
    const long cm = std::lround(std::clamp(w.distance_m, 0.0, 999.0) * 100.0);
    std::snprintf(text, sizeof text,
                  "leader %.20s holds: its way to its start passes %ld.%02ld m from %.31s's "
                  "%.20s (heard %.1f s ago, min %.2f m)",
                  cfg_->leader.c_str(), cm / 100, cm % 100,
                  w.daemon < ids.size() ? ids[w.daemon].c_str() : "?", f.drone[w.drone].name,
                  std::clamp(w.age_s, 0.0, core::kSilentDown_s), cfg_->safety.min_separation_m);
  }
  if (!way_held_) {
    event(out, -1, "formup", text);
    std::memcpy(way_saved_, alert_, sizeof alert_);
  }
  way_held_ = true;
  set_field(alert_, text);
  return false;
}

// The leader waits where it took off (advance_leader_hold). Control-loop safe.
bool ControlStep::leader_waits() const noexcept {
  return lead_hold_ && sup_.state() == FleetState::forming;
}

// The leader's daemon, every tick: the mark while taking off; the wait for the follower
// daemons (all wait -> the joint plan is asked: FormationSwitch::request_formup joint; one does
// not within kFormupReady_s and is silent or flies its own form-up, or not within
// kFormupReadyMax_s -> formup_fallback); the end of the flown paths. Control-loop safe.
void ControlStep::advance_cross_formup(double t, Outputs& out) noexcept {
  if (xf_ == CrossFormup::none) {
    if (sup_.state() == FleetState::taking_off && shared_.id == 0)
      shared_.formup = true;  // the mark: the follower daemons hold for this one
    else if (shared_.id == 0 && shared_.formup)
      shared_ = core::SharedSwitch{};
    return;
  }
  const FormationSwitch::Phase ph = fs_.phase();
  if (ph == FormationSwitch::Phase::idle || xf_ == CrossFormup::flying) {
    // Flown, or the fleet is down: the form-up is over (a shared one withdrawn).
    if (ph == FormationSwitch::Phase::formup_flying) return;
    if (xf_ != CrossFormup::flying) acks_ = core::AckBook{};  // a form-up's (none after a go)
    xf_ = CrossFormup::none;
    if (shared_.formup) shared_ = core::SharedSwitch{};
    return;
  }
  if ((xf_ == CrossFormup::planning || xf_ == CrossFormup::fallback) &&
      ph == FormationSwitch::Phase::formup_held)
    return formup_held(out, "the fleet left forming/flying while the form-up was planned");
  if (xf_ != CrossFormup::ready_wait) return;
  const auto remote = listed_followers();
  std::size_t missing = 0;
  if (core::formup_ready(remote, remote.size(), t, &missing)) {
    if (fs_.request_formup(sup_, leader_, cur_slot_, formation_, plan_limits(), planner_, remote, t,
                           true)) {
      xf_ = CrossFormup::planning;
      return;
    }
    return formup_fallback(t, out, "the joint form-up was not asked (too many drones or busy)");
  }
  if (t - xf_since_ < core::kFormupReady_s) return;
  // Past kFormupReady_s, still waiting while every follower daemon is fresh and none flies a
  // form-up of its own: one whose drone is slow to take off (its takeoff reply came 20 s late
  // in a loaded two-daemon flight) is still taking off, and comes (up to kFormupReadyMax_s).
  const auto& ids = cfg_->dds.follower_daemons;
  char no[160];
  const bool coming =
      core::check_followers(remote, ids, t, core::kFollowerTimeout_s, no, sizeof no);
  const double waited = t - xf_since_;
  if (coming && waited < core::kFormupReadyMax_s) return;
  char why[104];
  if (coming)
    std::snprintf(why, sizeof why, "follower daemon %.31s did not wait for the form-up in %.1f s",
                  missing < ids.size() ? ids[missing].c_str() : "?", waited);
  else
    std::snprintf(why, sizeof why, "no joint form-up (%.80s)", no);
  formup_fallback(t, out, why);
}

// A held form-up plan is back. The joint one is shared (SharedSwitch with formup, a new switch
// id) and the acks are asked; A's own fallback plan is flown now if it clears every follower
// daemon's drones (check_formup), else its followers hold. Control-loop safe.
void ControlStep::formup_planned(double t, Outputs& out) noexcept {
  const PlanResult& p = fs_.result();
  if (xf_ == CrossFormup::fallback) {
    if (!check_formup(t, out)) {
      xf_ = CrossFormup::held;
      return;
    }
    fs_.begin_formup(t);
    xf_ = CrossFormup::flying;
    event(out, -1, "formup", "its own followers form up alone: clear of the follower daemons'");
    return;
  }
  if (xf_ != CrossFormup::planning) return;
  const auto remote = listed_followers();
  const int f = p.formation >= 0 ? p.formation : formation_;
  core::share_plan(
      p, remote, n_, ++switch_id_,
      cfg_->formations.empty() ? "" : cfg_->formations[static_cast<std::size_t>(f)].name.c_str(),
      shared_);
  shared_.formup = true;
  acks_ = core::open_acks(switch_id_, remote, t);
  xf_ = CrossFormup::acking;
  char text[104];
  std::snprintf(text, sizeof text, "form-up %u planned for %zu drones here and there: %zu acks",
                static_cast<unsigned>(switch_id_), p.n, acks_.n);
  event(out, -1, "formup", text);
}

// The leader's daemon: the shared form-up starts when every follower daemon acked it (as a
// switch: kSwitchLead_s ahead, so that the go reaches them first); no ack within kAckTimeout_s,
// or one dropped -> formup_fallback (the shared one withdrawn: nobody flies it). No supervisor
// command: a form-up flies in forming/flying. Control-loop safe.
void ControlStep::advance_formup_acks(double t, Outputs& out) noexcept {
  if (fs_.phase() != FormationSwitch::Phase::formup_held) {  // the fleet is down
    acks_ = core::AckBook{};
    shared_ = core::SharedSwitch{};
    xf_ = CrossFormup::none;
    return;
  }
  std::size_t missing = 0;
  const core::AckVerdict v =
      core::take_acks(acks_, listed_followers(), t, core::kAckTimeout_s, &missing);
  if (v == core::AckVerdict::waiting) return;
  if (v == core::AckVerdict::timed_out || v == core::AckVerdict::dropped) {
    char why[160];
    const auto& ids = cfg_->dds.follower_daemons;
    core::ack_refusal(why, sizeof why, missing < ids.size() ? ids[missing].c_str() : "?", acks_.id,
                      core::kAckTimeout_s, v == core::AckVerdict::dropped, "form-up");
    return formup_fallback(t, out, why);
  }
  shared_.go = true;
  shared_.start_s = t + core::kSwitchLead_s;
  acks_ = core::AckBook{};
  fs_.begin_formup(shared_.start_s);
  xf_ = CrossFormup::flying;
  joint_flown_ = true;  // every follower daemon flies it: their drones go with the leader
  const PlanResult& p = fs_.plan();
  char text[104];
  std::snprintf(text, sizeof text, "form-up %u across %zu daemons: %d ms, min separation %d mm",
                static_cast<unsigned>(shared_.id), cfg_->dds.follower_daemons.size() + 1,
                static_cast<int>(p.total_duration_s * 1000),
                static_cast<int>(p.min_separation_m * 1000));
  event(out, -1, "formup", text);
}

// No joint form-up (`why`): the shared one is withdrawn (the follower daemons keep holding their
// drones where they took off). With every follower daemon's state fresh, its own followers'
// form-up is planned with their drones as fixed points (checked in formup_planned); a silent
// one's drones are nowhere known: its followers hold. A follower daemon flying a form-up of its
// own (it never saw the mark) passes: its drones are known, and holding A's followers for it
// would end every switch of the flight. Control-loop safe.
void ControlStep::formup_fallback(double t, Outputs& out, const char* why) noexcept {
  acks_ = core::AckBook{};
  shared_ = core::SharedSwitch{};
  const auto remote = listed_followers();
  char text[160];
  char silent[160];
  if (!core::check_followers(remote, cfg_->dds.follower_daemons, t, core::kFollowerTimeout_s,
                             silent, sizeof silent, true)) {  // B's own form-up: known, passes
    std::snprintf(text, sizeof text, "%.60s: holding (%.60s)", silent, why);
    return formup_held(out, text);
  }
  if (!fs_.request_formup(sup_, leader_, cur_slot_, formation_, plan_limits(), planner_, remote, t,
                          false)) {
    std::snprintf(text, sizeof text, "%.80s; its own form-up was not asked: holding", why);
    return formup_held(out, text);
  }
  xf_ = CrossFormup::fallback;
  std::snprintf(text, sizeof text, "%.80s: its own followers alone, if clear of the others'", why);
  event(out, -1, "formup", text);
}

// The leader's daemon's followers hold where they took off (FormationSwitch formup_held) until
// the fleet is down; `why` goes to the events and the status alert. Control-loop safe.
void ControlStep::formup_held(Outputs& out, const char* why) noexcept {
  xf_ = CrossFormup::held;
  event(out, -1, "formup", why);
  set_field(alert_, why);
}

// A follower daemon holding its drones where they took off for the leader daemon's form-up
// (the share's mark seen since its start): a shared form-up (formup set) is checked
// (core::check_shared_switch), held and acked, and flown from its go's start
// (core::shared_start_time). Stale, withdrawn, or a go late or out of bounds (as a switch's):
// dropped, the drones keep holding, alert. No form-up within kFormupWait_s: alert (still
// waiting). Control-loop safe.
void ControlStep::follow_formup(double t, Outputs& out) noexcept {
  const core::SharedSwitch& sw = remote_sample_.sw;
  const bool fresh = remote_fresh(t);
  char text[104];
  if (held_id_ != 0) {
    if (!fresh) return drop_formup(out, "the share is stale");
    if (sw.id != held_id_ || !sw.formup)
      return drop_formup(out, "withdrawn by the leader's daemon");
    if (!sw.go) return;
    const double start = core::shared_start_time(remote_sample_);
    if (start < t - core::kMaxGoLate_s) {
      std::snprintf(text, sizeof text, "its go came %.2f s after its start", t - start);
      return drop_formup(out, text);
    }
    if (sw.start_offset_s < core::kMinStartOffset_s ||
        sw.start_offset_s > core::kMaxStartOffset_s) {
      std::snprintf(text, sizeof text, "start offset %.2f s outside [%.1f, %.1f] s",
                    sw.start_offset_s, core::kMinStartOffset_s, core::kMaxStartOffset_s);
      return drop_formup(out, text);
    }
    fs_.begin_formup(start);
    std::snprintf(text, sizeof text, "form-up %u: flown with the leader's daemon",
                  static_cast<unsigned>(held_id_));
    event(out, -1, "formup", text);
    return;
  }
  if (!formup_wait_) {  // refused, dropped or a late join's conflict: holding, no switch
    if (fresh && sw.id != 0 && !sw.formup && waited_id_ != sw.id) {  // said once (A refuses it)
      waited_id_ = sw.id;
      std::snprintf(text, sizeof text,
                    "switch %u not held: the drones hold where they are (the form-up was not "
                    "flown)",
                    static_cast<unsigned>(sw.id));
      event(out, -1, "switch", text);
    }
    return;
  }
  if (!formup_alerted_ && t - formup_since_ > core::kFormupWait_s) {
    formup_alerted_ = true;
    std::snprintf(text, sizeof text,
                  "no form-up from the leader's daemon in %.0f s: holding where they took off",
                  core::kFormupWait_s);
    event(out, -1, "formup", text);
    set_field(alert_, text);
  }
  if (!fresh || !sw.formup || sw.id == 0 || sw.id == done_id_) return;
  for (std::size_t i = 0; i < n_; ++i) active_[i] = follower_active(i);
  char why[160];
  if (!core::check_shared_switch(sw, own_names_, std::span<const bool>(active_.get(), n_), why,
                                 sizeof why)) {
    done_id_ = sw.id;
    formup_wait_ = false;
    std::snprintf(text, sizeof text, "form-up refused: %.60s: holding", why);
    event(out, -1, "formup", text);
    set_field(alert_, text);
    return;
  }
  PlanResult& p = fs_.hold_buffer();
  core::plan_from_shared(sw, own_names_, p);
  p.formation = formation_;
  held_id_ = sw.id;
  std::snprintf(text, sizeof text, "form-up %u held: acknowledged (%zu drones here)",
                static_cast<unsigned>(held_id_), p.n);
  event(out, -1, "formup", text);
}

// A follower daemon's own form-up (it never saw the leader daemon's mark: a late join, or a
// leader's daemon that does not list it), when its fleet reaches `forming` (after the climb):
// each active drone's straight way from where it is to its slot, leader frame (eq. 2) at this
// tick, is checked against fixed points (core::check_join): the leader (the origin) and the
// leader daemon's followers of its latest share, each where it is and at its slot. Its own
// drones are not checked against each other here (its form-up plan keeps them apart). Closer
// than safety.min_separation_m to one: no form-up; its drones hold where they are in the leader
// frame (FormationSwitch formup_held, as a dropped joint form-up), with an event "formup" and
// the status alert naming the drones and the distance ("form-up not flown: uav4 would pass
// 0.31 m from a's uav2 (its slot) (min 0.50 m): holding"). The share carries the first
// core::kMaxDaemonDrones of the leader daemon's drones; one without followers: the leader
// only. A leader's daemon with more drones than that (its share's followers_total) cannot be
// checked: no form-up, the drones hold the same way ("form-up not flown: lab-a flies 40 drones,
// its share carries 16: the ways cannot be checked: holding"). Carrying all of them instead
// (fleet cap 1024) would make the share ~100 kB at the loop rate for every follower daemon.
// Control-loop safe.
bool ControlStep::join_clear(Outputs& out) noexcept {
  const auto& L = sup_.drone(leader_);
  const core::Pose leader{L.position, core::quat_from_yaw(L.yaw), L.yaw};
  const core::RemoteLeaderSample& s = remote_sample_;
  const double sep = cfg_->safety.min_separation_m;
  if (s.followers_total > s.n_followers) {
    char text[192];
    std::snprintf(text, sizeof text,
                  "form-up not flown: %.20s flies %zu drones, its share carries %zu: the ways "
                  "cannot be checked: holding",
                  s.source, s.followers_total, s.n_followers);
    fs_.hold_formup(sup_, leader_, cur_slot_);
    event(out, -1, "formup", text);
    set_field(alert_, text);
    return false;
  }
  core::Vec3 fixed[1 + 2 * core::kMaxDaemonDrones];
  int owner[1 + 2 * core::kMaxDaemonDrones];  // the share's follower of each point (-1: leader)
  std::size_t m = 0;
  fixed[m] = core::Vec3::Zero();
  owner[m++] = -1;
  for (std::size_t j = 0; j < std::min(s.n_followers, core::kMaxDaemonDrones); ++j) {
    const core::FollowerDrone& f = s.follower[j];
    if (!f.active) continue;
    fixed[m] = core::Vec3(f.lx, f.ly, f.dz);  // where it is ...
    owner[m++] = static_cast<int>(j);
    fixed[m] = core::Vec3(f.slot.lx, f.slot.ly, f.slot.dz);  // ... and its slot
    owner[m++] = static_cast<int>(j);
  }
  core::JoinClearance worst;
  worst.distance_m = 1e9;
  int who = -1;
  for (std::size_t i = 0; i < n_; ++i) {
    if (!follower_active(i)) continue;
    const core::Vec3 from = core::to_leader_frame(leader, sup_.drone(i).position);
    const core::Vec3 to(cur_slot_[i].lx, cur_slot_[i].ly, cur_slot_[i].dz);
    const core::JoinClearance c = core::check_join(std::span(&from, 1), std::span(&to, 1),
                                                   std::span<const core::Vec3>(fixed, m), sep);
    if (!c.clear && (who < 0 || !(c.distance_m >= worst.distance_m))) {
      worst = c;
      who = static_cast<int>(i);
    }
  }
  if (who < 0) return true;
  const int p = worst.point;
  const int j = p >= 0 ? owner[p] : -1;
  const bool at_slot = p > 0 && p % 2 == 0;  // points 1, 3, ...: where; 2, 4, ...: the slot
  char other[80];
  if (p < 0 || j < 0)
    std::snprintf(other, sizeof other, "the leader %.20s", cfg_->leader.c_str());
  else
    std::snprintf(other, sizeof other, "%.20s's %.20s (%s)", s.source,
                  s.follower[static_cast<std::size_t>(j)].name,
                  at_slot ? "its slot" : "where it is");
  const long cm = std::isfinite(worst.distance_m)
                      ? std::lround(std::clamp(worst.distance_m, 0.0, 999.0) * 100.0)
                      : -1;
  char text[192];
  if (cm < 0)
    std::snprintf(text, sizeof text,
                  "form-up not flown: the way of %.20s to its slot is unknown: holding",
                  drone_name(who));
  else
    std::snprintf(text, sizeof text,
                  "form-up not flown: %.20s would pass %ld.%02ld m from %.60s (min %.2f m): "
                  "holding",
                  drone_name(who), cm / 100, cm % 100, other, sep);
  fs_.hold_formup(sup_, leader_, cur_slot_);
  event(out, who, "formup", text);
  set_field(alert_, text);
  return false;
}

// A follower daemon's held form-up dropped (`why`): its drones keep holding where they took
// off, alert; not waited for again this flight. Control-loop safe.
void ControlStep::drop_formup(Outputs& out, const char* why) noexcept {
  char text[104];
  std::snprintf(text, sizeof text, "form-up %u dropped: %.50s: holding",
                static_cast<unsigned>(held_id_), why);
  event(out, -1, "formup", text);
  set_field(alert_, text);
  done_id_ = held_id_;
  held_id_ = 0;
  formup_wait_ = false;
}

}  // namespace skein::daemon
