// Over 500 lines on purpose: the fleet state machine and its per-drone safety rules (mocap loss,
// geofence, separation, battery, link) are one decision per tick and are tested as one.
#include "skein/core/supervisor.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "skein/core/external_reference.hpp"
#include "skein/core/names.hpp"

namespace skein::core {

// The names live in core/names.hpp (one table per enum, also used for parsing).
const char* to_string(FleetState s) noexcept {
  return name_of(kFleetStateNames, s).data();
}
const char* to_string(LinkState s) noexcept {
  return name_of(kLinkStateNames, s).data();
}
const char* to_string(FlightStatus s) noexcept {
  return name_of(kFlightStatusNames, s).data();
}
const char* to_string(DroneMode m) noexcept {
  return name_of(kDroneModeNames, m).data();
}
const char* to_string(Reason r) noexcept {
  return name_of(kReasonNames, r).data();
}
const char* to_string(Action a) noexcept {
  return name_of(kActionNames, a).data();
}

namespace {
bool finite(const Vec3& v) noexcept {
  return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z());
}
bool inside(const Vec3& p, const Vec3& lo, const Vec3& hi) noexcept {
  return (p.array() >= lo.array()).all() && (p.array() <= hi.array()).all();
}
bool movable(DroneMode m) noexcept {
  return m == DroneMode::track || m == DroneMode::form || m == DroneMode::hold;
}
void write_reason(std::span<char> out, const char* text) noexcept {
  if (out.empty()) return;
  std::snprintf(out.data(), out.size(), "%s", text);
}
}  // namespace

Supervisor::Supervisor(const SupervisorParams& params, std::vector<std::string> names,
                       std::size_t leader)
    : params_(params),
      names_(std::move(names)),
      leader_(leader),
      drones_(names_.size()),
      near_(names_.size()),
      events_(event_capacity(names_.size())) {
  if (leader_ >= drones_.size()) leader_ = 0;
  if (!drones_.empty()) order_.push_back(leader_);
  for (std::size_t i = 0; i < drones_.size(); ++i)
    if (i != leader_) order_.push_back(i);
}

bool Supervisor::airborne_state() const noexcept {
  switch (state_) {
    case FleetState::taking_off:
    case FleetState::forming:
    case FleetState::flying:
    case FleetState::switching:
    case FleetState::holding:
    case FleetState::landing:
      return true;
    default:
      return false;
  }
}

void Supervisor::push_event(const SupervisorEvent& e) noexcept {
  if (n_events_ < events_.size())
    events_[n_events_++] = e;
  else
    ++dropped_events_;
}

void Supervisor::set_state(FleetState s, double t, Reason why) noexcept {
  if (s == state_) return;
  SupervisorEvent e;
  e.kind = SupervisorEvent::Kind::fleet_state;
  e.from_state = state_;
  e.to_state = s;
  e.reason = s == FleetState::holding ? hold_reason_ : why;
  push_event(e);
  state_ = s;
  state_since_ = t;
  if (s == FleetState::forming || s == FleetState::taking_off) traj_time_ = 0.0;
  if (s == FleetState::emergency)
    for (std::size_t i = 0; i < drones_.size(); ++i) {
      want(i, Action::emergency, t);
      set_mode(i, DroneMode::emergency, Reason::fleet, t);
    }
}

void Supervisor::want(std::size_t i, Action a, double t) noexcept {
  auto& d = drones_[i];
  d.out.action = a;
  ++d.out.action_seq;
  d.action_time = t;
}

void Supervisor::set_mode(std::size_t i, DroneMode m, Reason r, double t) noexcept {
  auto& o = drones_[i].out;
  if (o.mode == m && o.reason == r) return;
  const DroneMode prev = o.mode;
  o.mode = m;
  o.reason = r;
  SupervisorEvent e;
  e.kind = SupervisorEvent::Kind::drone_mode;
  e.drone = static_cast<int>(i);
  e.mode = m;
  e.reason = r;
  push_event(e);
  if (m == prev) return;
  if (m == DroneMode::hold) {
    o.hold_position = o.position;
    o.hold_yaw = o.yaw;
  }
  if (m == DroneMode::land && o.action != Action::land) want(i, Action::land, t);
  if (m == DroneMode::takeoff && o.action != Action::takeoff) want(i, Action::takeoff, t);
}

void Supervisor::retire(std::size_t i, Reason r) noexcept {
  auto& d = drones_[i];
  if (d.out.retired) return;
  d.out.retired = true;
  d.retire_reason = r;
}

bool Supervisor::plausible(const Vec3& from, double from_t, const Vec3& to,
                           double to_t) const noexcept {
  const double dt = to_t - from_t;
  if (!(dt > 0.0)) return false;
  return (to - from).norm() <= params_.max_speed_mps * dt + params_.jump_tolerance_m;
}

void Supervisor::ingest(std::size_t i, const DroneInput& in, double t) noexcept {
  auto& d = drones_[i];
  auto& o = d.out;
  // A sample of a body that is not bound is not used: the body may be another drone's (two
  // bindings on one streaming id, a renamed model). The mocap sources stop writing such poses;
  // this holds even if one did not, so the mocap-loss rules act on an unbound drone.
  if (in.has_sample && in.binding.bound() && in.sample_time_s > d.last_sample_seen) {
    d.last_sample_seen = in.sample_time_s;
    const double ts = in.sample_time_s;
    const Quat q = in.orientation;
    const bool sane = finite(in.position) && std::isfinite(q.w()) && std::isfinite(q.x()) &&
                      std::isfinite(q.y()) && std::isfinite(q.z()) && q.norm() > 0.5;
    if (in.sample_valid) {
      bool accept = false;
      bool reseed = false;
      if (!sane || tilt_of(q.normalized()) > params_.max_tilt_rad) {
        d.streak = 0;
      } else if (!o.tracked || plausible(o.position, d.accepted_time, in.position, ts)) {
        accept = true;
      } else {
        // Implausible jump: a single outlier, or the start of a real relocation.
        if (d.streak > 0 && plausible(d.streak_pos, d.streak_time, in.position, ts))
          ++d.streak;
        else
          d.streak = 1;
        d.streak_pos = in.position;
        d.streak_time = ts;
        if (d.streak >= params_.reseed_count) accept = reseed = true;
      }
      if (accept) {
        // Velocity from samples at least 2 ms apart (closer ones only add timing noise).
        if (o.tracked && !reseed && ts - d.accepted_time < 0.002) {
          // keep the previous velocity estimate
        } else if (o.tracked && !reseed && ts > d.accepted_time) {
          const Vec3 v = (in.position - o.position) / (ts - d.accepted_time);
          o.velocity = params_.velocity_alpha * v + (1.0 - params_.velocity_alpha) * o.velocity;
        } else {
          o.velocity = Vec3::Zero();
        }
        o.position = in.position;
        o.yaw = yaw_of(q.normalized());
        d.accepted_time = ts;
        o.tracked = true;
        d.streak = 0;
        if (reseed) {
          SupervisorEvent e;
          e.kind = SupervisorEvent::Kind::reseeded;
          e.drone = static_cast<int>(i);
          push_event(e);
        }
      } else {
        ++o.rejected_poses;
        SupervisorEvent e;
        e.kind = SupervisorEvent::Kind::pose_rejected;
        e.drone = static_cast<int>(i);
        push_event(e);
      }
    }
  }
  o.mocap_age_s = o.tracked ? t - d.accepted_time : 1e9;
  o.pose_ok = o.tracked && o.mocap_age_s <= params_.mocap_hover_timeout_s;
  o.airborne = in.flight != FlightStatus::landed;
}

void Supervisor::drone_rules(std::size_t i, double t) noexcept {
  (void)t;
  auto& d = drones_[i];
  auto& o = d.out;
  const bool flight_state = airborne_state() && state_ != FleetState::landing;
  if (d.in.link == LinkState::lost) {
    if (!d.link_was_lost && flight_state && o.airborne) retire(i, Reason::link_lost);
    d.link_was_lost = true;
    return;
  }
  if (d.link_was_lost && d.in.link == LinkState::ok) {
    d.link_was_lost = false;
    if (o.retired && d.retire_reason == Reason::link_lost) d.retire_reason = Reason::link_back;
  }
  if (!flight_state || !o.airborne || o.retired) return;
  if (d.in.battery_pct < params_.battery_floor_pct) {
    retire(i, Reason::battery);
    return;
  }
  if (d.in.flight == FlightStatus::flying && o.pose_ok) {
    const Vec3 ahead = o.position + o.velocity * params_.geofence_lookahead_s;
    if (!inside(o.position, params_.geofence_min, params_.geofence_max) ||
        !inside(ahead, params_.geofence_min, params_.geofence_max)) {
      retire(i, Reason::geofence);
      return;
    }
  }
  if (i != leader_ && o.tracked && o.mocap_age_s > params_.mocap_land_timeout_s)
    retire(i, Reason::mocap_lost);
  if (i != leader_ && !o.tracked && state_ != FleetState::taking_off) retire(i, Reason::mocap_lost);
}

void Supervisor::fleet_rules(double t) noexcept {
  const auto& L = drones_[leader_];
  const double in_state = t - state_since_;
  const bool leader_out = L.out.retired;
  // The leader's age for the leader-lost rules: its mocap age, or an external reference's age
  // when it flies one (core/external_reference.hpp): a stale reference is a lost leader.
  const double age = leader_age(L.out.mocap_age_s, reference_age_s_, params_.reference_timeout_s,
                                params_.leader_hold_timeout_s);
  switch (state_) {
    case FleetState::idle:
    case FleetState::emergency:
      break;
    case FleetState::landed:
      if (in_state >= params_.landed_dwell_s) set_state(FleetState::idle, t);
      break;
    case FleetState::taking_off: {
      if (leader_out) {
        set_state(FleetState::landing, t);
        break;
      }
      bool all_up = true;
      for (const auto& d : drones_)
        if (!d.out.retired && d.in.flight != FlightStatus::flying) all_up = false;
      if (all_up) {
        set_state(FleetState::forming, t);
      } else if (t - last_launch_t_ > params_.takeoff_timeout_s) {
        for (std::size_t i = 0; i < drones_.size(); ++i)
          if (drones_[i].in.flight != FlightStatus::flying) retire(i, Reason::takeoff_failed);
        set_state(FleetState::landing, t);
      }
      break;
    }
    case FleetState::forming:
    case FleetState::flying:
    case FleetState::switching:
      if (leader_out) {
        set_state(FleetState::landing, t);
      } else if (!L.out.tracked || age > params_.leader_hold_timeout_s) {
        resume_state_ = state_;
        hold_reason_ = Reason::leader_lost;
        set_state(FleetState::holding, t);
      } else if (state_ == FleetState::forming && in_state >= params_.form_up_s) {
        set_state(FleetState::flying, t);
      } else if (state_ == FleetState::switching && t >= switch_end_) {
        set_state(FleetState::flying, t);
      }
      break;
    case FleetState::holding:
      if (leader_out) {
        set_state(FleetState::landing, t);
      } else if (hold_reason_ == Reason::leader_lost) {
        if (!L.out.tracked || age > params_.leader_land_timeout_s) {
          set_state(FleetState::landing, t);
        } else if (age <= params_.leader_hold_timeout_s) {
          const FleetState back = resume_state_ == FleetState::switching && t >= switch_end_
                                      ? FleetState::flying
                                      : resume_state_;
          hold_reason_ = Reason::none;
          set_state(back, t);
        }
      }
      break;
    case FleetState::landing: {
      bool down = true;
      for (const auto& d : drones_)
        if (d.out.airborne && d.in.link != LinkState::lost) down = false;
      if (down) set_state(FleetState::landed, t);
      break;
    }
  }
}

void Supervisor::decide(std::size_t i, double t) noexcept {
  auto& d = drones_[i];
  auto& o = d.out;
  const auto propose = [&d](std::size_t, DroneMode m, Reason r, double) {
    d.next_mode = m;
    d.next_reason = r;
  };
  if (state_ == FleetState::emergency) {
    propose(i, DroneMode::emergency, Reason::fleet, t);
    return;
  }
  if (!o.airborne) {
    d.stray_since = -1.0;
    if (state_ == FleetState::taking_off && !o.retired)
      propose(i, d.launched ? DroneMode::takeoff : DroneMode::off, Reason::fleet, t);
    else
      propose(i, DroneMode::off, o.retired ? d.retire_reason : Reason::none, t);
    return;
  }
  if (d.in.link == LinkState::lost) {
    propose(i, DroneMode::off, Reason::link_lost, t);
    return;
  }
  const bool idle_like = state_ == FleetState::idle || state_ == FleetState::landed;
  if (idle_like && !o.retired) {
    if (d.stray_since < 0.0) d.stray_since = t;
    if (t - d.stray_since >= params_.stray_hold_s) retire(i, Reason::stray);
  }
  if (o.retired || state_ == FleetState::landing) {
    propose(i, DroneMode::land, o.retired ? d.retire_reason : Reason::fleet, t);
    if (d.in.flight != FlightStatus::landing && t - d.action_time > params_.land_retry_s)
      want(i, Action::land, t);
    return;
  }
  if (d.mismatch) {
    propose(i, DroneMode::hover, Reason::telemetry_mismatch, t);
    return;
  }
  if (state_ == FleetState::taking_off && d.in.flight == FlightStatus::taking_off) {
    propose(i, DroneMode::takeoff, Reason::fleet, t);
    return;
  }
  if (!o.pose_ok) {
    propose(i, DroneMode::hover, Reason::mocap_lost, t);
    return;
  }
  if (idle_like) {
    propose(i, DroneMode::hold, Reason::stray, t);
    return;
  }
  if (state_ == FleetState::holding) {
    propose(i, DroneMode::hold,
            hold_reason_ == Reason::leader_lost ? Reason::leader_lost : Reason::fleet, t);
    return;
  }
  if (state_ == FleetState::taking_off) {  // up already; waits for the others
    propose(i, DroneMode::hold, Reason::fleet, t);
    return;
  }
  propose(i, i == leader_ ? DroneMode::track : DroneMode::form, Reason::fleet, t);
}

void Supervisor::separation() noexcept {
  const double min_sep = params_.min_separation_m;
  if (!(min_sep > 0.0)) return;  // no drone is ever closer than "closest" below
  const auto rank = [this](std::size_t i) { return i == leader_ ? -1L : static_cast<long>(i); };
  // The drones another may have to keep clear of: airborne, tracked, and either posed or out of
  // control. Only those within min_sep matter, so the grid's 3 x 3 cells of min_sep hold them all.
  const auto obstacle = [this](std::size_t j) {
    const auto& b = drones_[j];
    return b.out.airborne && b.out.tracked && (b.in.link == LinkState::lost || b.out.pose_ok);
  };
  near_.build(
      drones_.size(), min_sep,
      [this](std::size_t j) -> const Vec3& { return drones_[j].out.position; }, obstacle);
  for (std::size_t i = 0; i < drones_.size(); ++i) {
    auto& a = drones_[i];
    if (!movable(a.next_mode)) continue;
    bool conflict = false;
    double closest = min_sep;
    std::size_t closest_j = drones_.size();
    near_.near(a.out.position, [&](std::size_t j) {
      if (j == i) return;
      const auto& b = drones_[j];
      const bool uncontrolled = b.in.link == LinkState::lost;
      const double dist = (a.out.position - b.out.position).norm();
      // The closest (the first in list order on a tie, as a scan of every pair would find).
      if (dist > closest || (dist == closest && (!conflict || j > closest_j))) return;
      // b outranks a, or b cannot be controlled: a stops its approach (the closest such b).
      if (uncontrolled || rank(j) < rank(i)) {
        conflict = true;
        closest = dist;
        closest_j = j;
        a.out.avoid_point = b.out.position;
      }
    });
    if (conflict) {
      a.next_mode = DroneMode::keep_clear;
      a.next_reason = Reason::separation;
    }
  }
}

void Supervisor::step(std::span<const DroneInput> in, double t) noexcept {
  const double dt = stepped_ ? std::max(0.0, t - last_t_) : 0.0;
  last_t_ = t;
  stepped_ = true;
  for (std::size_t i = 0; i < drones_.size(); ++i) {
    auto& d = drones_[i];
    if (i < in.size()) {
      d.in = in[i];
      d.have_input = true;
    }
    ingest(i, d.in, t);
  }
  for (std::size_t i = 0; i < drones_.size(); ++i) drone_rules(i, t);
  takeoff_rules(t);
  telemetry_rules(t);
  fleet_rules(t);
  for (std::size_t i = 0; i < drones_.size(); ++i) decide(i, t);
  separation();
  for (std::size_t i = 0; i < drones_.size(); ++i)
    set_mode(i, drones_[i].next_mode, drones_[i].next_reason, t);
  if (state_ == FleetState::flying || state_ == FleetState::switching) traj_time_ += dt;
}

bool Supervisor::check(const Command& cmd, std::span<char> reason) const noexcept {
  char buf[288];
  const char* st = to_string(state_);
  switch (cmd.kind) {
    case CommandKind::start:
      if (state_ != FleetState::idle && state_ != FleetState::landed) {
        std::snprintf(buf, sizeof buf,
                      "cannot start: the fleet is %s (start only from idle or landed)", st);
        write_reason(reason, buf);
        return false;
      }
      for (std::size_t i = 0; i < drones_.size(); ++i) {
        const auto& d = drones_[i];
        const char* n = names_[i].c_str();
        if (d.in.link != LinkState::ok) {
          std::snprintf(buf, sizeof buf, "cannot start: %s link is %s", n, to_string(d.in.link));
        } else if (d.out.airborne) {
          std::snprintf(buf, sizeof buf, "cannot start: %s is airborne (%s)", n,
                        to_string(d.in.flight));
        } else if (d.in.battery_pct < params_.battery_floor_pct) {
          std::snprintf(buf, sizeof buf, "cannot start: %s battery %d%% is below the floor %d%%", n,
                        static_cast<int>(d.in.battery_pct),
                        static_cast<int>(params_.battery_floor_pct));
        } else if (!d.in.binding.bound()) {
          char why[200];
          describe(d.in.binding, why, sizeof why);
          std::snprintf(buf, sizeof buf, "cannot start: %s %s", n, why);
        } else if (!d.out.pose_ok) {
          std::snprintf(buf, sizeof buf, "cannot start: %s has no fresh mocap pose", n);
        } else {
          continue;
        }
        write_reason(reason, buf);
        return false;
      }
      return true;
    case CommandKind::stop:
      if (state_ == FleetState::emergency) {
        for (std::size_t i = 0; i < drones_.size(); ++i)
          if (drones_[i].out.airborne && drones_[i].in.link != LinkState::lost) {
            std::snprintf(buf, sizeof buf, "cannot stop: %s still airborne after the emergency",
                          names_[i].c_str());
            write_reason(reason, buf);
            return false;
          }
      }
      return true;
    case CommandKind::formation:
      if (state_ != FleetState::flying) {
        std::snprintf(buf, sizeof buf, "formation switch only while flying (the fleet is %s)", st);
        write_reason(reason, buf);
        return false;
      }
      if (!(cmd.switch_duration_s >= 0.0) || !std::isfinite(cmd.switch_duration_s)) {
        write_reason(reason, "formation switch: invalid transition duration");
        return false;
      }
      return true;
    case CommandKind::trajectory:
      if (state_ != FleetState::forming && state_ != FleetState::flying &&
          !(state_ == FleetState::holding && hold_reason_ != Reason::leader_lost)) {
        std::snprintf(buf, sizeof buf,
                      "trajectory change only while forming, flying or held (the fleet is %s)", st);
        write_reason(reason, buf);
        return false;
      }
      return true;
    case CommandKind::hold:
      if (state_ != FleetState::forming && state_ != FleetState::flying &&
          state_ != FleetState::switching) {
        std::snprintf(buf, sizeof buf, "cannot hold: the fleet is %s", st);
        write_reason(reason, buf);
        return false;
      }
      return true;
    case CommandKind::land: {
      if (cmd.drone >= static_cast<int>(drones_.size())) {
        write_reason(reason, "land: no such drone");
        return false;
      }
      if (cmd.drone < 0) {
        if (state_ == FleetState::landing) {
          write_reason(reason, "already landing");
          return false;
        }
        if (state_ == FleetState::emergency) {
          write_reason(reason, "emergency: motors are off");
          return false;
        }
        bool any = airborne_state();
        for (const auto& d : drones_) any = any || d.out.airborne;
        if (!any) {
          write_reason(reason, "nothing is flying");
          return false;
        }
        return true;
      }
      const auto& d = drones_[static_cast<std::size_t>(cmd.drone)];
      const char* n = names_[static_cast<std::size_t>(cmd.drone)].c_str();
      if (!d.out.airborne && state_ != FleetState::taking_off) {
        std::snprintf(buf, sizeof buf, "%s is not flying", n);
      } else if (d.out.retired || d.out.mode == DroneMode::land || state_ == FleetState::landing) {
        std::snprintf(buf, sizeof buf, "%s is already landing", n);
      } else if (state_ == FleetState::emergency) {
        std::snprintf(buf, sizeof buf, "emergency: motors are off");
      } else {
        return true;
      }
      write_reason(reason, buf);
      return false;
    }
    case CommandKind::emergency:
      return true;
  }
  write_reason(reason, "unknown command");
  return false;
}

void Supervisor::apply(const Command& cmd, double t) noexcept {
  char scratch[8];
  if (!check(cmd, scratch)) return;
  switch (cmd.kind) {
    case CommandKind::start:
      for (auto& d : drones_) {
        d.out.retired = false;
        d.retire_reason = Reason::none;
        d.stray_since = -1.0;
      }
      hold_reason_ = Reason::none;
      set_state(FleetState::taking_off, t);
      begin_takeoff(t);
      break;
    case CommandKind::stop:
      if (state_ == FleetState::idle || state_ == FleetState::landed ||
          state_ == FleetState::emergency) {
        bool any = false;
        for (const auto& d : drones_) any = any || d.out.airborne;
        set_state(any && state_ != FleetState::emergency ? FleetState::landing : FleetState::idle,
                  t);
      } else {
        set_state(FleetState::landing, t);
      }
      break;
    case CommandKind::formation:
      switch_end_ = t + cmd.switch_duration_s;
      set_state(FleetState::switching, t);
      break;
    case CommandKind::trajectory:
      hold_reason_ = Reason::none;
      if (state_ == FleetState::forming) traj_time_ = 0.0, state_since_ = t;
      set_state(FleetState::forming, t);
      break;
    case CommandKind::hold:
      hold_reason_ = Reason::none;
      set_state(FleetState::holding, t);
      break;
    case CommandKind::land:
      if (cmd.drone < 0 || static_cast<std::size_t>(cmd.drone) == leader_) {
        set_state(FleetState::landing, t);
      } else {
        retire(static_cast<std::size_t>(cmd.drone), Reason::operator_land);
        set_mode(static_cast<std::size_t>(cmd.drone), DroneMode::land, Reason::operator_land, t);
      }
      break;
    case CommandKind::emergency:
      set_state(FleetState::emergency, t);
      break;
  }
}

}  // namespace skein::core
