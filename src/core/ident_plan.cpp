// The identification schedule (see ident_plan.hpp).
#include "skein/core/ident_plan.hpp"

#include <cmath>

namespace skein::core {

IdentPlan make_ident_plan(std::uint32_t drone_mask, std::uint8_t axis_mask,
                          const IdentParams& params) noexcept {
  IdentPlan p;
  p.params = params;
  for (std::size_t d = 0; d < kMaxIdentDrones; ++d) {
    if ((drone_mask & (1u << d)) == 0) continue;
    for (std::size_t k = 0; k < 4; ++k) {
      if ((axis_mask & (1u << k)) == 0) continue;
      p.segments[p.count++] = IdentSegment{static_cast<std::uint16_t>(d), kAllAxes[k]};
    }
  }
  return p;
}

IdentNow ident_at(const IdentPlan& plan, double t) noexcept {
  IdentNow now;
  const double seg = plan.params.segment_s();
  if (!std::isfinite(t) || t < 0.0) t = 0.0;
  if (plan.count == 0 || !(seg > 0.0) || t >= seg * static_cast<double>(plan.count)) {
    now.done = true;
    return now;
  }
  now.segment = static_cast<std::size_t>(t / seg);
  if (now.segment >= plan.count) now.segment = plan.count - 1;
  now.t_in = t - seg * static_cast<double>(now.segment);
  const IdentParams& q = plan.params;
  const double a = q.amplitude(plan.segments[now.segment].axis);
  if (now.t_in >= q.lead_s && now.t_in < q.lead_s + q.step_s) {
    now.open_loop = true;
    now.u = a;
  } else if (now.t_in >= q.lead_s + q.step_s && now.t_in < q.lead_s + 2.0 * q.step_s) {
    now.open_loop = true;
    now.u = -a;
  }
  return now;
}

}  // namespace skein::core
