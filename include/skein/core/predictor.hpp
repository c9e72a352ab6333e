// Delay compensation by state prediction: the drone's state d ahead, from its last measured
// state and the rc commands already sent and not yet acting.
//
// A Tello answers a command d seconds after it is sent (core/axis_model.hpp); a feedback law on
// the measured state therefore acts on the past. This is a state predictor (the "predictor" /
// finite spectrum assignment of Manitius & Olbrot, IEEE TAC 24(4), 1979; Kwon & Pearson, IEEE
// TAC 25(2), 1980): the law is fed
//     x_hat(t_to) = Phi(t_to - t_m) x(t_m) + integral_{t_m}^{t_to} Phi(t_to - s) B u(s - d) ds
// i.e. the model (FOPDT per axis) integrated exactly from the measurement (time t_m: position,
// velocity) through the commands in the history (each in effect from its send time + d), to
// t_to = the time the command now being computed will start acting (now + d). Unlike a Smith
// predictor (which corrects the model's output by the measured one) it starts from the measured
// state each tick, so a disturbance (a gust) is seen as soon as the mocap sees it.
//
// Axes x and y are integrated in the body frame of the measured yaw (the yaw turned during the
// horizon, ~0.1-0.2 s, is neglected), z and yaw on their own. The velocity is the measured one
// (the supervisor's low-passed finite difference).
// Everything here is fixed-size and allocation-free: control-loop safe.
#pragma once

#include <array>
#include <cstddef>

#include "skein/core/axis_model.hpp"
#include "skein/core/geometry.hpp"
#include "skein/core/rc.hpp"

namespace skein::core {

/// The law's four axis inputs (axis_model.hpp: u_x = rc b, u_y = -rc a, u_z = rc c,
/// u_yaw = -rc d).
struct AxisInputs {
  double x = 0.0, y = 0.0, z = 0.0, yaw = 0.0;
  double of(Axis a) const noexcept { return by_axis(a, x, y, z, yaw); }
};

/// The law's axis inputs that an rc command stands for (the inverse of formation_law.hpp's
/// mapping a = -u_y, b = u_x, c = u_z, d = -u_yaw). Control-loop safe.
inline AxisInputs law_inputs(const Rc& rc) noexcept {
  return {static_cast<double>(rc.b), -static_cast<double>(rc.a), static_cast<double>(rc.c),
          -static_cast<double>(rc.d)};
}

/// The commands sent to one drone, oldest first; a fixed ring (the oldest is overwritten).
/// At 50 Hz it holds 2.5 s, far more than any delay.
class CommandHistory {
 public:
  static constexpr std::size_t kCapacity = 128;
  /// Records a command sent at time t (s; times must not decrease). Control-loop safe.
  void push(double t, const AxisInputs& u) noexcept;
  void clear() noexcept { count_ = 0; }
  std::size_t size() const noexcept { return count_; }
  /// The k-th oldest entry (k < size()). Control-loop safe.
  double time(std::size_t k) const noexcept { return t_[index(k)]; }
  const AxisInputs& inputs(std::size_t k) const noexcept { return u_[index(k)]; }
  /// The command in effect (as sent) at time t: the newest sent at or before t; zero when none.
  /// Control-loop safe.
  AxisInputs sent_at(double t) const noexcept;

 private:
  std::size_t index(std::size_t k) const noexcept { return (head_ + k) % kCapacity; }
  std::array<double, kCapacity> t_{};
  std::array<AxisInputs, kCapacity> u_{};
  std::size_t head_ = 0, count_ = 0;
};

/// A drone's kinematic state (world frame, yaw counter-clockwise).
struct KinematicState {
  Vec3 position = Vec3::Zero();
  Vec3 velocity = Vec3::Zero();
  double yaw = 0.0;
  double yaw_rate = 0.0;
};

/// The state at t_to predicted from `measured` (at t_m) through the model and the commands in
/// `history` (header comment). t_to <= t_m returns `measured`. Non-finite input returns
/// `measured` unchanged. Control-loop safe.
KinematicState predict(const DroneModel& model, const CommandHistory& history,
                       const KinematicState& measured, double t_m, double t_to) noexcept;

/// One axis of predict(): state s at t_m advanced to t_to with input u(s) = history's axis
/// command sent at s - d. Control-loop safe.
AxisState predict_axis(const AxisModel& m, const CommandHistory& history, Axis axis, AxisState s,
                       double t_m, double t_to) noexcept;

}  // namespace skein::core
