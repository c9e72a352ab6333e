// The supervisor's staggered takeoff with its identity check, and the in-flight telemetry check
// (the rules are described in supervisor.hpp; the comparison itself is core/flight_checks).
#include <cstdio>

#include "skein/core/supervisor.hpp"

namespace skein::core {

void Supervisor::begin_takeoff(double t) noexcept {
  for (auto& d : drones_) {
    d.ground_z = d.out.position.z();
    d.ground_tof_cm = d.in.tello.has ? d.in.tello.tof_cm : 0;
    d.launched = d.verified = d.mismatch = false;
    d.check.reset(d.ground_z);
    d.note[0] = '\0';
    d.out.suspect = -1;
    d.out.mismatch = Mismatch{};
  }
  next_launch_ = 0;
  last_launch_t_ = t;
  if (params_.checks.staggered_takeoff) {
    launch_next(t);
  } else {
    while (next_launch_ < order_.size()) launch_next(t);
  }
}

void Supervisor::launch_next(double t) noexcept {
  if (next_launch_ >= order_.size()) return;
  auto& d = drones_[order_[next_launch_++]];
  d.launched = true;
  d.launch_time = t;
  last_launch_t_ = t;
}

bool Supervisor::leader_already_up(double t) noexcept {
  if (state_ != FleetState::taking_off) return false;
  if (!params_.checks.staggered_takeoff) return true;
  if (next_launch_ == 0 || order_[next_launch_ - 1] != leader_ || drones_[leader_].verified)
    return false;
  drones_[leader_].verified = true;
  launch_next(t);
  return true;
}

bool Supervisor::risen(std::size_t i) const noexcept {
  const auto& d = drones_[i];
  return d.out.tracked && d.out.position.z() - d.ground_z >= params_.checks.takeoff_rise_m;
}

// The drone's own telemetry says it is up: the link says flying, or its tof rose as far as a
// risen body would.
bool Supervisor::telemetry_up(std::size_t i) const noexcept {
  const auto& d = drones_[i];
  if (d.in.flight == FlightStatus::flying) return true;
  return d.in.tello.has &&
         (d.in.tello.tof_cm - d.ground_tof_cm) * 0.01 >= params_.checks.takeoff_rise_m;
}

void Supervisor::alert(std::size_t i, Reason r) noexcept {
  SupervisorEvent e;
  e.kind = SupervisorEvent::Kind::alert;
  e.drone = static_cast<int>(i);
  e.reason = r;
  push_event(e);
}

void Supervisor::identity_failed(std::size_t i, int other, double t) noexcept {
  auto& d = drones_[i];
  const char* me = names_[i].c_str();
  if (other >= 0)
    std::snprintf(d.note, sizeof d.note,
                  "%s's takeoff raised %s's body: swapped addresses or rigid bodies", me,
                  names_[static_cast<std::size_t>(other)].c_str());
  else
    std::snprintf(d.note, sizeof d.note,
                  "%s is up by its telemetry but no body rose in %.1f s: wrong address or body", me,
                  params_.checks.identity_timeout_s);
  d.out.suspect = other;
  retire(i, Reason::identity);
  alert(i, Reason::identity);
  set_state(FleetState::landing, t, Reason::identity);
}

// Staggered takeoff: the drone launched last must be the one whose body rises, and no body of
// a drone not yet launched may rise. O(drones), fixed storage.
void Supervisor::takeoff_rules(double t) noexcept {
  if (state_ != FleetState::taking_off || !params_.checks.staggered_takeoff || next_launch_ == 0)
    return;
  const std::size_t c = order_[next_launch_ - 1];
  auto& d = drones_[c];
  if (d.out.retired) {  // out for another reason (battery, link): the next one goes
    launch_next(t);
    return;
  }
  for (std::size_t k = next_launch_; k < order_.size(); ++k) {
    const std::size_t j = order_[k];
    if (!drones_[j].out.retired && risen(j)) {
      identity_failed(c, static_cast<int>(j), t);
      return;
    }
  }
  if (d.verified) return;
  if (risen(c)) {
    d.verified = true;
    launch_next(t);
    return;
  }
  if (t - d.launch_time >= params_.checks.identity_timeout_s && telemetry_up(c))
    identity_failed(c, -1, t);
}

// In flight: each airborne drone's mocap against its own telemetry (core/flight_checks).
void Supervisor::telemetry_rules(double t) noexcept {
  const bool in_flight = state_ == FleetState::forming || state_ == FleetState::flying ||
                         state_ == FleetState::switching || state_ == FleetState::holding;
  for (std::size_t i = 0; i < drones_.size(); ++i) {
    auto& d = drones_[i];
    auto& o = d.out;
    if (!params_.checks.telemetry_check || !in_flight || d.mismatch || o.retired || !o.airborne ||
        d.in.flight != FlightStatus::flying || d.in.link != LinkState::ok || !o.pose_ok) {
      d.check.pause();
      continue;
    }
    Mismatch m;
    if (!d.check.step(params_.checks, d.in.tello, o.position, o.velocity, o.yaw, t, m)) continue;
    d.mismatch = true;
    o.mismatch = m;
    const char* me = names_[i].c_str();
    switch (m.quantity) {
      case CheckQuantity::height:
        std::snprintf(d.note, sizeof d.note,
                      "%s telemetry mismatch: height mocap %.2f m, tof %.2f m (%.2f m apart)", me,
                      m.mocap, m.telemetry, m.mocap - m.telemetry);
        break;
      case CheckQuantity::velocity:
        std::snprintf(d.note, sizeof d.note,
                      "%s telemetry mismatch: velocity mocap %.2f,%.2f vgx/vgy %.2f,%.2f m/s", me,
                      m.mocap, m.mocap2, m.telemetry, m.telemetry2);
        break;
      case CheckQuantity::yaw_rate:
        std::snprintf(d.note, sizeof d.note,
                      "%s telemetry mismatch: yaw rate mocap %.2f, Tello %.2f rad/s", me, m.mocap,
                      m.telemetry);
        break;
      case CheckQuantity::none:
        break;
    }
    alert(i, Reason::telemetry_mismatch);
  }
}

}  // namespace skein::core
