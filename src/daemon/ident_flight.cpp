// The identification flight, loop side (see ident_flight.hpp).
#include "skein/daemon/ident_flight.hpp"

#include <cmath>

#include "skein/core/predictor.hpp"

namespace skein::daemon {

bool IdentFlight::begin(const core::IdentPlan& plan, double t, const char** why) noexcept {
  if (state_ == State::flying) {
    *why = "an identification flight is running";
    return false;
  }
  if (fitting()) {
    *why = "the last identification is still being fitted";
    return false;
  }
  if (plan.count == 0) {
    *why = "nothing to identify";
    return false;
  }
  record_.plan = plan;
  record_.count.fill(0);
  record_.disturbed.fill(false);
  state_ = State::flying;
  t0_ = t;
  now_ = core::ident_at(plan, 0.0);
  started_segment_ = SIZE_MAX;
  return true;
}

bool IdentFlight::advance(double t, IdentSink* sink) noexcept {
  if (state_ != State::flying) return false;
  now_ = core::ident_at(record_.plan, t - t0_);
  if (!now_.done) return false;
  state_ = State::idle;
  record_.busy.store(true, std::memory_order_release);
  if (sink != nullptr)
    sink->submit(record_);
  else
    record_.busy.store(false, std::memory_order_release);
  return true;
}

bool IdentFlight::disturb() noexcept {
  if (state_ != State::flying || now_.done || record_.disturbed[now_.segment]) return false;
  record_.disturbed[now_.segment] = true;
  return true;
}

bool IdentFlight::testing(std::size_t i) const noexcept {
  return state_ == State::flying && !now_.done && record_.plan.segments[now_.segment].drone == i;
}

core::Target IdentFlight::target(const core::DroneStatus& st, const core::Vec3* nearest) noexcept {
  if (started_segment_ != now_.segment) {
    started_segment_ = now_.segment;
    start_pos_ = st.position;
    start_yaw_ = st.yaw;
    last_yaw_ = st.yaw;
    unwrapped_yaw_ = 0.0;
    sign_ = 1.0;
    const core::Axis axis = record_.plan.segments[now_.segment].axis;
    if (nearest != nullptr && (axis == core::Axis::x || axis == core::Axis::y)) {
      const double c = std::cos(start_yaw_), s = std::sin(start_yaw_);
      const core::Vec2 dir = axis == core::Axis::x ? core::Vec2(c, s) : core::Vec2(-s, c);
      const core::Vec2 rel = (*nearest - start_pos_).head<2>();
      if (dir.dot(rel) > 0.0) sign_ = -1.0;  // the neighbour is ahead on this axis: go back first
    }
  }
  core::Target t;
  t.position = start_pos_;
  t.yaw = start_yaw_;
  return t;
}

void IdentFlight::override(tello::RcCommand& rc, core::LawState& law) const noexcept {
  if (!now_.open_loop) return;
  const double u = sign_ * now_.u;
  const auto stick = static_cast<std::int8_t>(core::to_rc(u));
  switch (record_.plan.segments[now_.segment].axis) {
    case core::Axis::x:  // u_x = rc b
      rc.b = stick;
      law.x = core::PidState{};
      break;
    case core::Axis::y:  // u_y = -rc a
      rc.a = static_cast<std::int8_t>(-stick);
      law.y = core::PidState{};
      break;
    case core::Axis::z:  // u_z = rc c
      rc.c = stick;
      law.z = core::PidState{};
      break;
    case core::Axis::yaw:  // u_yaw = -rc d
      rc.d = static_cast<std::int8_t>(-stick);
      law.yaw = core::PidState{};
      break;
  }
}

void IdentFlight::record(const core::DroneStatus& st, double t,
                         const tello::RcCommand& rc) noexcept {
  const std::size_t s = now_.segment;
  std::size_t& n = record_.count[s];
  if (n >= IdentRecord::kPerSegment) return;
  IdentSample& x = record_.segment(s)[n++];
  x.t_cmd = t;
  x.t_meas = t - st.mocap_age_s;
  const core::Vec3 d = st.position - start_pos_;
  const double c = std::cos(start_yaw_), sn = std::sin(start_yaw_);
  unwrapped_yaw_ += core::wrap_angle(st.yaw - last_yaw_);
  last_yaw_ = st.yaw;
  const core::Axis axis = record_.plan.segments[s].axis;
  x.u = core::law_inputs(rc).of(axis);
  double along_x = c * d.x() + sn * d.y(), along_y = -sn * d.x() + c * d.y();
  double z = st.position.z();
  x.p = core::by_axis(axis, along_x, along_y, z, unwrapped_yaw_);
}

}  // namespace skein::daemon
