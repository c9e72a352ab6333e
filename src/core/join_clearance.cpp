// A late join's clearance: the pure rules (see join_clearance.hpp).
#include "skein/core/join_clearance.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace skein::core {

namespace {

// min over s in [0, 1] of |r + s d|.
double least_norm(const Vec3& r, const Vec3& d) noexcept {
  const double dd = d.squaredNorm();
  const double s = dd > 0 ? std::clamp(-r.dot(d) / dd, 0.0, 1.0) : 0.0;
  return (r + s * d).norm();
}

bool finite(const Vec3& v) noexcept {
  return v.allFinite();
}

}  // namespace

double segment_point_distance(const Vec3& a, const Vec3& b, const Vec3& q) noexcept {
  return least_norm(a - q, b - a);
}

double paths_distance(const Vec3& a0, const Vec3& b0, const Vec3& a1, const Vec3& b1) noexcept {
  return least_norm(a1 - a0, (b1 - a1) - (b0 - a0));
}

JoinClearance check_join(std::span<const Vec3> from, std::span<const Vec3> to,
                         std::span<const Vec3> fixed, double min_separation_m) noexcept {
  JoinClearance c;
  c.distance_m = std::numeric_limits<double>::infinity();
  const std::size_t n = std::min(from.size(), to.size());
  const auto take = [&](double d, std::size_t k, int other, int point) {
    if (!(d >= c.distance_m) || std::isnan(d)) {
      if (std::isnan(c.distance_m)) return;  // the first unknown one stays named
      c.distance_m = d;
      c.drone = static_cast<int>(k);
      c.other = other;
      c.point = point;
    }
  };
  for (std::size_t k = 0; k < n; ++k) {
    if (!finite(from[k]) || !finite(to[k])) {
      take(std::numeric_limits<double>::quiet_NaN(), k, -1, -1);
      continue;
    }
    for (std::size_t q = 0; q < fixed.size(); ++q)
      take(finite(fixed[q]) ? segment_point_distance(from[k], to[k], fixed[q])
                            : std::numeric_limits<double>::quiet_NaN(),
           k, -1, static_cast<int>(q));
    for (std::size_t j = k + 1; j < n; ++j)
      if (finite(from[j]) && finite(to[j]))
        take(paths_distance(from[k], to[k], from[j], to[j]), k, static_cast<int>(j), -1);
  }
  c.clear = !std::isnan(c.distance_m) && c.distance_m >= min_separation_m;
  if (c.clear) c.drone = c.other = c.point = -1;
  return c;
}

}  // namespace skein::core
