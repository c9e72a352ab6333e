// Form-up and formation switching as one phase with explicit state. The transitions:
//   idle            -> formup_planning  the fleet goes taking_off -> forming (a plan is asked)
//   formup_planning -> formup_flying    the plan is back and the fleet is forming or flying
//   formup_planning -> idle             the plan is infeasible, or the fleet left forming/flying
//   formup_flying   -> idle             the paths are done, or the fleet left forming/flying
//   idle            -> switch_planning  the operator's `formation` (a plan is asked)
//   switch_planning -> switch_flying    the plan is back and the supervisor agrees
//   switch_planning -> idle             the plan is infeasible or the supervisor refuses
//   switch_flying   -> idle             the fleet left switching (the followers keep the ends)
//   switch_planning -> switch_held      across daemons (leader's daemon): the plan is back and
//                                       waits for every follower daemon's ack (hold())
//   idle            -> switch_held      across daemons (follower daemon): the leader daemon's
//                                       plan, checked, held until its go (hold_buffer(), hold())
//   switch_held     -> switch_flying    go: begin_switch(start), the start may be ahead of now
//   switch_held     -> idle             refused, timed out or withdrawn (abandon_switch())
//   idle            -> formup_held      across daemons: the followers hold where they took off
//                                       (hold_formup()) while the joint form-up is waited for
//   formup_held     -> formup_planning  a plan whose result is held (request_formup, held)
//   formup_planning -> formup_held      that plan is back (formup_ready / formup_unplanned)
//   formup_held     -> formup_flying    begin_formup(start): the caller checked it (or acked)
//   formup_held     -> idle             the fleet is down (landing, landed, idle, emergency)
//
// Form-up: from taking_off to forming, the followers fly planned paths (leader frame) from where
// they took off to their slots, so they never cross the leader or each other; while the plan is
// being made they stay put (leader frame). A switch: the followers fly planned paths from their
// commanded slots to the assigned slots of the new formation (core/switch_plan.hpp).
// The plans are made off the loop by a Planner (daemon/planner.hpp); this class holds the
// request and result buffers (sized at construction) and the state. Control-loop safe except the
// constructor.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "skein/core/cross_switch.hpp"
#include "skein/core/supervisor.hpp"
#include "skein/daemon/planner.hpp"

namespace skein::daemon {

/// The planner's limits from the config (control.transition_s, transition_max_speed_mps,
/// safety.min_separation_m).
struct PlanLimits {
  double duration_s = 3.0;
  double max_speed_mps = 0.0;
  double min_separation_m = 0.5;
};

class FormationSwitch {
 public:
  enum class Phase : std::uint8_t {
    idle,
    formup_planning,
    formup_flying,
    switch_planning,
    switch_held,
    switch_flying,
    formup_held
  };
  /// What poll() took from the planner.
  enum class Polled : std::uint8_t {
    nothing,           // no result, or a stale one (discarded)
    formup_started,    // the form-up paths are flown from now
    formup_unplanned,  // no form-up plan (reason()): straight to the slots (held: holding)
    formup_ready,      // a held form-up plan is back (result()): begin_formup() or keep holding
    switch_ready,      // the switch plan is back, feasible: the caller asks the supervisor
    switch_infeasible  // the switch plan failed (reason()): the caller refuses the request
  };

  /// Buffers for n drones. Not control-loop safe.
  explicit FormationSwitch(std::size_t n);

  Phase phase() const noexcept { return phase_; }
  /// The refusal of an operator `formation` request in this phase, or nullptr.
  const char* switch_refusal() const noexcept;
  /// A reload must wait while a plan is being made or a switch is flown.
  bool blocks_reload() const noexcept;
  bool switch_flying() const noexcept { return phase_ == Phase::switch_flying; }
  /// How long the form-up still flies at t (s): its paths' end - t while they are flown, the
  /// shortest form-up (the request's duration) while it is planned, else 0. Control-loop safe.
  double formup_left(double t) const noexcept;

  /// Back to idle, plans dropped (a new mission).
  void reset() noexcept { phase_ = Phase::idle; }

  /// The fleet went taking_off -> forming: plans the followers' paths from where they are to
  /// `cur_slot` (the formation's slots). A busy planner (a stale switch plan queued) only loses
  /// the form-up plan: straight to the slots.
  /// Across daemons (`remote`, the follower daemons' states at t; the result is then held:
  /// poll() says formup_ready, the followers hold where they are until begin_formup()):
  /// `joint` plans their active drones too, each from where it is to its own slot
  /// (core::add_remote_followers formup; indices from core::remote_index(n, daemon, drone));
  /// else they are fixed points the plan is checked against (core::add_fixed_followers;
  /// result().conflict_path). False: nothing submitted (a switch is on, or the planner is busy).
  bool request_formup(const core::Supervisor& sup, std::size_t leader,
                      std::span<const core::Slot> cur_slot, int formation, const PlanLimits& lim,
                      Planner& planner, std::span<const core::FollowerSample> remote = {},
                      double t = 0, bool joint = false) noexcept;
  /// Across daemons: the followers hold where they are (leader frame, at their slots' height)
  /// from now, no plan asked: the leader's daemon waits to plan the joint form-up, a follower
  /// daemon waits for it. Control-loop safe.
  void hold_formup(const core::Supervisor& sup, std::size_t leader,
                   std::span<const core::Slot> cur_slot) noexcept;
  /// From formup_held, with a plan in result() (formup_ready, or a follower daemon's
  /// hold_buffer()): its paths are flown from t (which may be ahead of now: the followers stay
  /// on their paths' starts until then). Control-loop safe.
  void begin_formup(double t) noexcept;
  /// Plans a switch of the active followers from `cur_slot` to formation `f`'s `target` slots;
  /// with `remote` (the follower daemons' states, checked: core/cross_switch.hpp) their active
  /// drones too, in ONE assignment (indices from core::remote_index(n, daemon, drone)). A switch
  /// being flown ends first (its followers keep their path ends). False (nothing changed; `why`,
  /// when given, says which): too many remote drones (core::add_remote_followers' reason), or
  /// "the switch planner is busy".
  bool request_switch(std::uint64_t op, int f, std::span<const core::Slot> target,
                      const core::Supervisor& sup, std::size_t leader,
                      std::span<core::Slot> cur_slot, int& formation, const PlanLimits& lim,
                      Planner& planner, std::span<const core::FollowerSample> remote = {},
                      char* why = nullptr, std::size_t why_n = 0) noexcept;

  /// Takes a planner result, if one is back (call every tick: a form-up being planned is
  /// dropped here when the fleet state `st` is neither forming nor flying).
  Polled poll(Planner& planner, core::FleetState st, double t) noexcept;
  /// After switch_ready (or from switch_held): the switch is flown from t (the supervisor
  /// agreed; t may be ahead of now: the followers stay on their paths' starts until then) ...
  void begin_switch(double t) noexcept;
  /// After switch_ready: the plan (result()) is held until begin_switch() or abandon_switch()
  /// (a switch across daemons waits for the follower daemons' acks); the planner is not polled
  /// meanwhile.
  void hold() noexcept { phase_ = Phase::switch_held; }
  /// A follower daemon: the buffer to write the leader daemon's plan into, then hold() (a
  /// switch; only when idle) or begin_formup() at the go (a form-up; from formup_held).
  PlanResult& hold_buffer() noexcept { return *in_; }
  /// ... or not (the supervisor refused, no ack, withdrawn): idle.
  void abandon_switch() noexcept { phase_ = Phase::idle; }
  /// The last result poll() took (switch_ready, switch_infeasible, formup_unplanned: its
  /// reason), valid until begin_switch().
  const PlanResult& result() const noexcept { return *in_; }
  /// The paths being flown (after formup_started / begin_switch()).
  const PlanResult& plan() const noexcept { return *plan_; }

  /// The end of a phase in fleet state `st`: the form-up when its paths are done or the fleet
  /// left forming/flying; a switch when the fleet left switching (each follower's commanded slot
  /// becomes its path's end, `formation` the new one).
  void advance(core::FleetState st, double t, std::span<core::Slot> cur_slot,
               int& formation) noexcept;

  /// The slot follower i flies to at t: on its path while one is flown, where it took off while
  /// the form-up plan is made, else `commanded`.
  core::Slot slot(std::size_t i, double t, const core::Slot& commanded) const noexcept;
  /// The rate of slot(): leader-frame d/dt of (lx, ly, dz) on a planned path, else zero (for the
  /// feed-forward). Control-loop safe.
  core::Vec3 slot_velocity(std::size_t i, double t) const noexcept;

 private:
  void fill_followers(const core::Supervisor& sup, std::size_t leader,
                      std::span<const core::Slot> cur_slot, bool formup) noexcept;
  void finish_switch(std::span<core::Slot> cur_slot, int& formation) noexcept;
  void index_plan() noexcept;

  std::size_t n_;
  Phase phase_ = Phase::idle;
  std::uint64_t pending_op_ = 0;
  bool held_formup_ = false;            // the form-up being planned is held when it is back
  double start_t_ = 0;                  // when the paths being flown started
  std::vector<core::Slot> start_slot_;  // per drone: where it was (leader frame) at form-up
  std::vector<int> plan_index_;         // per drone: its path in plan_, or -1
  std::unique_ptr<PlanRequest> req_;
  std::unique_ptr<PlanResult> plan_;  // the paths being flown
  std::unique_ptr<PlanResult> in_;    // the last result taken from the planner
};

}  // namespace skein::daemon
