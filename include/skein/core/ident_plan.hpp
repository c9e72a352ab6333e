// The identification flight's schedule: which drone drives which axis open-loop, and with what
// stick, at each moment (skeinctl identify; the fit is core/identify.hpp).
//
// The drones are tested one at a time, axis by axis, each test one segment:
//   [0, lead_s)                       hold (the law holds the drone where the test began)
//   [lead_s, lead_s + step_s)         u = +amplitude on the axis (the others stay under the law)
//   [lead_s + step_s, lead_s + 2 step_s)   u = -amplitude (it comes back, and the fit sees both
//                                     signs: the direction asymmetry)
//   [lead_s + 2 step_s, segment_s)    hold again (the decay; the law returns it to its start)
// The whole segment is recorded (commands and positions) for the fit. With the defaults a drone
// travels about 0.4 m on x/y (k 0.0195 m/s per rc unit at +30 %), 0.3 m on z, 0.5 rad on yaw.
// Pure, fixed-size, allocation-free: control-loop safe.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "skein/core/axis_model.hpp"

namespace skein::core {

inline constexpr std::size_t kMaxIdentDrones = 16;  // drones per identification flight
inline constexpr std::size_t kMaxIdentSegments = kMaxIdentDrones * 4;

struct IdentParams {
  double lead_s = 1.0;
  double step_s = 1.2;
  double settle_s = 2.0;
  double amplitude_xy = 25.0;  // rc units
  double amplitude_z = 25.0;
  double amplitude_yaw = 25.0;

  double segment_s() const noexcept { return lead_s + 2.0 * step_s + settle_s; }
  double amplitude(Axis a) const noexcept {
    return by_axis(a, amplitude_xy, amplitude_xy, amplitude_z, amplitude_yaw);
  }
};

struct IdentSegment {
  std::uint16_t drone = 0;
  Axis axis = Axis::x;
};

/// The flight's segments, in order.
struct IdentPlan {
  IdentParams params;
  std::array<IdentSegment, kMaxIdentSegments> segments{};
  std::size_t count = 0;
  double duration_s() const noexcept { return params.segment_s() * static_cast<double>(count); }
};

/// Every (drone, axis) of the masks, drone by drone (drone_mask bit i = drone i, up to
/// kMaxIdentDrones drones; axis_mask bit k = kAllAxes[k]). Control-loop safe.
IdentPlan make_ident_plan(std::uint32_t drone_mask, std::uint8_t axis_mask,
                          const IdentParams& params = {}) noexcept;

/// What the schedule wants at time t since the flight began.
struct IdentNow {
  bool done = false;        // t is past the last segment
  std::size_t segment = 0;  // the segment t falls in (valid unless done)
  double t_in = 0.0;        // time since the segment began
  bool open_loop = false;   // the axis is driven open-loop now ...
  double u = 0.0;           // ... with this stick (law axis units, axis_model.hpp)
};

/// Control-loop safe.
IdentNow ident_at(const IdentPlan& plan, double t) noexcept;

}  // namespace skein::core
