// The state predictor (see predictor.hpp).
#include "skein/core/predictor.hpp"

#include <cmath>

#include "skein/core/frames.hpp"

namespace skein::core {

void CommandHistory::push(double t, const AxisInputs& u) noexcept {
  if (count_ == kCapacity) {
    head_ = (head_ + 1) % kCapacity;
    --count_;
  }
  const std::size_t i = index(count_);
  t_[i] = t;
  u_[i] = u;
  ++count_;
}

AxisInputs CommandHistory::sent_at(double t) const noexcept {
  for (std::size_t k = count_; k-- > 0;)
    if (time(k) <= t) return inputs(k);
  return AxisInputs{};
}

AxisState predict_axis(const AxisModel& m, const CommandHistory& h, Axis axis, AxisState s,
                       double t_m, double t_to) noexcept {
  const double d = m.delay_s;
  double t = t_m;
  // The first command acting after t_m: the entries sent after t_m - d, oldest first.
  std::size_t k = 0;
  while (k < h.size() && h.time(k) <= t_m - d) ++k;
  double u = h.sent_at(t_m - d).of(axis);
  while (t < t_to) {
    const double next = k < h.size() ? std::min(t_to, h.time(k) + d) : t_to;
    advance(m, s, u, next - t);
    t = next;
    if (k < h.size() && h.time(k) + d <= t) u = h.inputs(k++).of(axis);
  }
  return s;
}

KinematicState predict(const DroneModel& model, const CommandHistory& h, const KinematicState& x,
                       double t_m, double t_to) noexcept {
  if (!(t_to > t_m) || !std::isfinite(t_m) || !std::isfinite(t_to) || !x.position.allFinite() ||
      !x.velocity.allFinite() || !std::isfinite(x.yaw) || !std::isfinite(x.yaw_rate))
    return x;
  const Vec3 vb = world_to_body(x.velocity, x.yaw);  // body x forward, y left, z up
  const AxisState px = predict_axis(model.x, h, Axis::x, {0.0, vb.x()}, t_m, t_to);
  const AxisState py = predict_axis(model.y, h, Axis::y, {0.0, vb.y()}, t_m, t_to);
  const AxisState pz =
      predict_axis(model.z, h, Axis::z, {x.position.z(), x.velocity.z()}, t_m, t_to);
  const AxisState pyaw = predict_axis(model.yaw, h, Axis::yaw, {x.yaw, x.yaw_rate}, t_m, t_to);
  KinematicState out;
  const Vec3 dp = body_to_world(Vec3(px.p, py.p, 0.0), x.yaw);
  out.position = Vec3(x.position.x() + dp.x(), x.position.y() + dp.y(), pz.p);
  out.velocity = body_to_world(Vec3(px.v, py.v, 0.0), x.yaw);
  out.velocity.z() = pz.v;
  out.yaw = wrap_angle(pyaw.p);
  out.yaw_rate = pyaw.v;
  return out;
}

}  // namespace skein::core
