// The remote leader's rules (see remote_leader.hpp).
#include "skein/core/remote_leader.hpp"

#include <algorithm>
#include <cmath>

#include "skein/core/geometry.hpp"

namespace skein::core {

namespace {
bool airborne(FleetState s) noexcept {
  return s == FleetState::taking_off || s == FleetState::forming || s == FleetState::flying ||
         s == FleetState::switching || s == FleetState::holding;
}
}  // namespace

double remote_sample_time(const RemoteLeaderSample& s) noexcept {
  return static_cast<double>(s.receive_ns - std::max<std::int64_t>(0, s.age_at_send_ns)) * 1e-9;
}

double shared_start_time(const RemoteLeaderSample& s) noexcept {
  return remote_sample_time(s) + s.sw.start_offset_s;
}

DroneInput remote_leader_input(const RemoteLeaderSample& s) noexcept {
  DroneInput in;
  in.battery_pct = 100.0;
  if (s.receive_ns <= 0) return in;  // nothing heard: connecting, no sample, landed
  in.link = LinkState::ok;
  in.flight = s.flight;
  in.has_sample = s.leader_tracked;
  in.sample_time_s = remote_sample_time(s);
  in.sample_valid = s.leader_tracked;
  in.position = Vec3(s.position[0], s.position[1], s.position[2]);
  in.orientation = quat_from_yaw(s.yaw);
  in.binding.state = BindState::bound_by_name;
  return in;
}

KinematicState remote_leader_state(const RemoteLeaderSample& s, double t_to) noexcept {
  KinematicState x;
  const Vec3 p(s.position[0], s.position[1], s.position[2]);
  const Vec3 v(s.velocity[0], s.velocity[1], s.velocity[2]);
  const Vec3 a(s.acceleration[0], s.acceleration[1], s.acceleration[2]);
  const double dt = std::clamp(t_to - remote_sample_time(s), 0.0, kMaxRemoteExtrapolation_s);
  x.position = p + v * dt + 0.5 * a * dt * dt;
  x.velocity = v + a * dt;
  x.yaw = s.yaw;
  return x;
}

FollowFleet follow_fleet(FleetState a, FleetState b, bool fresh) noexcept {
  if (!fresh) return FollowFleet::none;
  const bool a_up = a == FleetState::taking_off || a == FleetState::forming ||
                    a == FleetState::flying || a == FleetState::switching;
  const bool a_down = a == FleetState::idle || a == FleetState::landing ||
                      a == FleetState::landed || a == FleetState::emergency;
  if (a_up && (b == FleetState::idle || b == FleetState::landed)) return FollowFleet::start;
  if (a_down && airborne(b)) return FollowFleet::land;
  return FollowFleet::none;
}

FollowStart follow_start(FleetState a, FlightStatus leader, FleetState b, bool fresh) noexcept {
  if (follow_fleet(a, b, fresh) != FollowFleet::start) return FollowStart::none;
  switch (leader) {
    case FlightStatus::landed:
      return FollowStart::with_takeoff;
    case FlightStatus::taking_off:
    case FlightStatus::flying:
      return FollowStart::in_flight;
    case FlightStatus::landing:
      break;
  }
  return FollowStart::none;
}

bool rejoin_latch(bool latched, FleetState a, bool fresh, FleetState b, Reason b_hold) noexcept {
  if (b == FleetState::holding && b_hold == Reason::leader_lost) return true;
  if (b == FleetState::forming || b == FleetState::flying || b == FleetState::switching)
    return false;
  const bool a_down = a == FleetState::idle || a == FleetState::landing ||
                      a == FleetState::landed || a == FleetState::emergency;
  if (fresh && a_down) return false;
  return latched;
}

}  // namespace skein::core
