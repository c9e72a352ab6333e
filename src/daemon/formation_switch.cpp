// Form-up and formation-switch phases (see formation_switch.hpp).
#include "skein/daemon/formation_switch.hpp"

#include <algorithm>
#include <cstdio>

#include "skein/core/frames.hpp"

namespace skein::daemon {

using core::FleetState;

FormationSwitch::FormationSwitch(std::size_t n)
    : n_(n),
      start_slot_(n, core::Slot{}),
      plan_index_(n, -1),
      req_(std::make_unique<PlanRequest>()),
      plan_(std::make_unique<PlanResult>()),
      in_(std::make_unique<PlanResult>()) {}

const char* FormationSwitch::switch_refusal() const noexcept {
  if (phase_ == Phase::switch_planning) return "a formation switch is being planned";
  if (phase_ == Phase::switch_held)
    return "a formation switch waits for the follower daemons' acknowledgements";
  if (phase_ == Phase::formup_planning || phase_ == Phase::formup_flying ||
      phase_ == Phase::formup_held)
    return "the followers are still forming up";
  return nullptr;
}

bool FormationSwitch::blocks_reload() const noexcept {
  return phase_ == Phase::formup_planning || phase_ == Phase::switch_planning ||
         phase_ == Phase::switch_held || phase_ == Phase::switch_flying ||
         phase_ == Phase::formup_held;
}

// The active followers (airborne, tracked, not retired) with their leader-frame positions
// (eq. 2: R(psi_L)^T (p_F - p_L) in x/y, the height difference in z). Form-up: each starts where
// it is, at its slot's height and yaw, and goes to its own slot (no assignment).
void FormationSwitch::fill_followers(const core::Supervisor& sup, std::size_t leader,
                                     std::span<const core::Slot> cur_slot, bool formup) noexcept {
  PlanRequest& q = *req_;
  q.n = 0;
  q.assign = !formup;
  const auto& L = sup.drone(leader);
  for (std::size_t i = 0; i < n_; ++i) {
    const auto& d = sup.drone(i);
    if (i == leader || d.retired || !d.airborne || !d.tracked) continue;
    const core::Vec2 rel = core::world_to_body(
        core::Vec2(d.position.x() - L.position.x(), d.position.y() - L.position.y()), L.yaw);
    q.drone[q.n] = static_cast<int>(i);
    if (formup) {
      core::Slot s;
      s.lx = rel.x();
      s.ly = rel.y();
      s.dz = cur_slot[i].dz;  // altitude straight to the slot's: they are side by side already
      s.dyaw = cur_slot[i].dyaw;
      start_slot_[i] = s;
      q.start[q.n] = s;
      q.current[q.n][0] = s.lx;
      q.current[q.n][1] = s.ly;
      q.current[q.n][2] = s.dz;
      q.target[q.n] = cur_slot[i];
    } else {
      q.start[q.n] = cur_slot[i];
      q.current[q.n][0] = rel.x();
      q.current[q.n][1] = rel.y();
      q.current[q.n][2] = d.position.z() - L.position.z();
    }
    ++q.n;
  }
}

bool FormationSwitch::request_formup(const core::Supervisor& sup, std::size_t leader,
                                     std::span<const core::Slot> cur_slot, int formation,
                                     const PlanLimits& lim, Planner& planner,
                                     std::span<const core::FollowerSample> remote, double t,
                                     bool joint) noexcept {
  if (phase_ == Phase::switch_planning || phase_ == Phase::switch_held) return false;
  PlanRequest& q = *req_;
  q.op_id = 0;
  q.formation = formation;
  fill_followers(sup, leader, cur_slot, true);
  q.n_fixed = 0;
  if (joint) {
    char why[160];
    if (!core::add_remote_followers(q, remote, n_, why, sizeof why, true)) return false;
  } else {
    core::add_fixed_followers(q, remote, t);
  }
  q.m = q.n;
  q.duration_s = lim.duration_s;
  q.max_speed_mps = lim.max_speed_mps;
  q.min_separation_m = lim.min_separation_m;
  const bool held = !remote.empty();
  if (planner.submit(q)) {
    phase_ = Phase::formup_planning;
    held_formup_ = held;
    return true;
  }
  if (phase_ == Phase::formup_planning) phase_ = held ? Phase::formup_held : Phase::idle;
  return false;
}

void FormationSwitch::hold_formup(const core::Supervisor& sup, std::size_t leader,
                                  std::span<const core::Slot> cur_slot) noexcept {
  fill_followers(sup, leader, cur_slot, true);  // start_slot_: where each one is
  phase_ = Phase::formup_held;
}

void FormationSwitch::begin_formup(double t) noexcept {
  std::swap(plan_, in_);
  phase_ = Phase::formup_flying;
  start_t_ = t;
  index_plan();
}

bool FormationSwitch::request_switch(std::uint64_t op, int f, std::span<const core::Slot> target,
                                     const core::Supervisor& sup, std::size_t leader,
                                     std::span<core::Slot> cur_slot, int& formation,
                                     const PlanLimits& lim, Planner& planner,
                                     std::span<const core::FollowerSample> remote, char* why,
                                     std::size_t why_n) noexcept {
  char none[1];
  if (why == nullptr || why_n == 0) {
    why = none;
    why_n = sizeof none;
  }
  PlanRequest& q = *req_;
  q.op_id = op;
  q.formation = f;
  fill_followers(sup, leader, cur_slot, false);
  q.n_fixed = 0;  // a switch plans every daemon's followers together: nothing fixed
  if (!remote.empty() && !core::add_remote_followers(q, remote, n_, why, why_n)) return false;
  q.m = std::min(target.size(), core::kMaxDrones);
  for (std::size_t k = 0; k < q.m; ++k) q.target[k] = target[k];
  q.duration_s = lim.duration_s;
  q.max_speed_mps = lim.max_speed_mps;
  q.min_separation_m = lim.min_separation_m;
  if (!planner.submit(q)) {
    std::snprintf(why, why_n, "the switch planner is busy");
    return false;
  }
  // A request in the tick the previous switch ended (the supervisor is flying again, the end
  // is taken at the tick's end): that switch ends here, its followers keep their path ends.
  if (phase_ == Phase::switch_flying) finish_switch(cur_slot, formation);
  phase_ = Phase::switch_planning;
  pending_op_ = op;
  return true;
}

FormationSwitch::Polled FormationSwitch::poll(Planner& planner, FleetState st, double t) noexcept {
  // A form-up still being planned when the fleet leaves forming/flying is dropped first: its
  // plan, when it comes back, is stale.
  // Held (across daemons): it holds instead.
  if (phase_ == Phase::formup_planning && st != FleetState::forming && st != FleetState::flying)
    phase_ = held_formup_ ? Phase::formup_held : Phase::idle;
  // in_ holds the plan (a follower daemon's: the leader daemon's)
  if (phase_ == Phase::switch_held || phase_ == Phase::formup_held) return Polled::nothing;
  if (!planner.poll(*in_)) return Polled::nothing;
  if (phase_ == Phase::formup_planning && in_->op_id == 0 && held_formup_) {
    phase_ = Phase::formup_held;
    if (!in_->feasible) return Polled::formup_unplanned;
    return st == FleetState::forming || st == FleetState::flying ? Polled::formup_ready
                                                                 : Polled::nothing;
  }
  if (phase_ == Phase::formup_planning && in_->op_id == 0) {
    phase_ = Phase::idle;
    if (!in_->feasible) return Polled::formup_unplanned;
    if (st != FleetState::forming && st != FleetState::flying) return Polled::nothing;
    std::swap(plan_, in_);
    phase_ = Phase::formup_flying;
    start_t_ = t;
    index_plan();
    return Polled::formup_started;
  }
  // Stale (e.g. after a restart): dropped.
  if (phase_ != Phase::switch_planning || in_->op_id != pending_op_) return Polled::nothing;
  if (!in_->feasible) {
    phase_ = Phase::idle;
    return Polled::switch_infeasible;
  }
  return Polled::switch_ready;  // phase stays switch_planning until begin/abandon
}

double FormationSwitch::formup_left(double t) const noexcept {
  if (phase_ == Phase::formup_planning) return req_->duration_s;
  if (phase_ != Phase::formup_flying) return 0.0;
  return std::max(0.0, plan_->total_duration_s - (t - start_t_));
}

void FormationSwitch::begin_switch(double t) noexcept {
  std::swap(plan_, in_);
  phase_ = Phase::switch_flying;
  start_t_ = t;
  index_plan();
}

void FormationSwitch::finish_switch(std::span<core::Slot> cur_slot, int& formation) noexcept {
  for (std::size_t k = 0; k < plan_->n; ++k)  // another daemon's drones are not ours to keep
    if (plan_->drone[k] >= 0 && static_cast<std::size_t>(plan_->drone[k]) < cur_slot.size())
      cur_slot[static_cast<std::size_t>(plan_->drone[k])] = plan_->path[k].end;
  if (plan_->formation >= 0) formation = plan_->formation;
  phase_ = Phase::idle;
  std::fill(plan_index_.begin(), plan_index_.end(), -1);
}

void FormationSwitch::advance(FleetState st, double t, std::span<core::Slot> cur_slot,
                              int& formation) noexcept {
  if (phase_ == Phase::formup_flying && ((st != FleetState::forming && st != FleetState::flying) ||
                                         t - start_t_ >= plan_->total_duration_s)) {
    phase_ = Phase::idle;  // the paths end on the config's slots: cur_slot already holds them
    std::fill(plan_index_.begin(), plan_index_.end(), -1);
  }
  if (phase_ == Phase::switch_flying && st != FleetState::switching)
    finish_switch(cur_slot, formation);
  if (phase_ == Phase::formup_held && (st == FleetState::landing || st == FleetState::landed ||
                                       st == FleetState::idle || st == FleetState::emergency))
    phase_ = Phase::idle;
}

core::Slot FormationSwitch::slot(std::size_t i, double t,
                                 const core::Slot& commanded) const noexcept {
  const bool flying = phase_ == Phase::formup_flying || phase_ == Phase::switch_flying;
  if (flying && plan_index_[i] >= 0)
    return core::sample(plan_->path[static_cast<std::size_t>(plan_index_[i])], t - start_t_);
  if (phase_ == Phase::formup_planning || phase_ == Phase::formup_held) return start_slot_[i];
  return commanded;
}

core::Vec3 FormationSwitch::slot_velocity(std::size_t i, double t) const noexcept {
  const bool flying = phase_ == Phase::formup_flying || phase_ == Phase::switch_flying;
  if (flying && plan_index_[i] >= 0)
    return core::sample_velocity(plan_->path[static_cast<std::size_t>(plan_index_[i])],
                                 t - start_t_);
  return core::Vec3::Zero();
}

void FormationSwitch::index_plan() noexcept {
  std::fill(plan_index_.begin(), plan_index_.end(), -1);
  for (std::size_t k = 0; k < plan_->n; ++k) {
    const int d = plan_->drone[k];
    if (d >= 0 && static_cast<std::size_t>(d) < n_)
      plan_index_[static_cast<std::size_t>(d)] = static_cast<int>(k);
  }
}

}  // namespace skein::daemon
