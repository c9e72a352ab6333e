// The external leader reference's rules (see external_reference.hpp).
#include "skein/core/external_reference.hpp"

#include <algorithm>
#include <cmath>

namespace skein::core {

double reference_age(const ReferenceSample& r, double since_s, double t) noexcept {
  const double last = r.receive_ns > 0 ? static_cast<double>(r.receive_ns) * 1e-9 : since_s;
  return t - std::max(last, since_s);
}

double leader_age(double mocap_age_s, double reference_age_s, double reference_timeout_s,
                  double leader_hold_timeout_s) noexcept {
  if (!(reference_age_s >= 0.0)) return mocap_age_s;
  return std::max(mocap_age_s, reference_age_s - reference_timeout_s + leader_hold_timeout_s);
}

Vec3 clamp_to_fence(const Vec3& p, const ReferenceLimits& lim) noexcept {
  Vec3 out;
  for (int k = 0; k < 3; ++k) {
    const double lo = lim.geofence_min[k] + kReferenceFenceMargin_m;
    const double hi = std::max(lo, lim.geofence_max[k] - kReferenceFenceMargin_m);
    out[k] = std::clamp(p[k], lo, hi);
  }
  return out;
}

Target reference_target(const ReferenceSample& r, const Vec3& prev, double prev_yaw, double dt,
                        const ReferenceLimits& lim) noexcept {
  Target target;
  target.position = prev;
  target.yaw = prev_yaw;
  const Vec3 want(r.x, r.y, r.z);
  if (r.receive_ns <= 0 || !want.allFinite() || !std::isfinite(r.yaw) || !prev.allFinite())
    return target;
  target.yaw = r.yaw;
  const Vec3 step = clamp_to_fence(want, lim) - prev;
  const double max_step = std::max(0.0, lim.max_speed_mps) * std::max(0.0, dt);
  const double n = step.norm();
  const Vec3 moved = n > max_step ? Vec3(step * (max_step / n)) : step;
  target.position = prev + moved;
  if (dt > 0.0) target.velocity = moved / dt;
  return target;
}

}  // namespace skein::core
