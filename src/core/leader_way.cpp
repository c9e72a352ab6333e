// The leader's way after a form-up across daemons not flown jointly (see leader_way.hpp).
#include "skein/core/leader_way.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "skein/core/join_clearance.hpp"

namespace skein::core {

LeaderWay check_leader_way(const Vec3& from, const Vec3& to, double yaw,
                           std::span<const FollowerSample> samples, double t,
                           double min_separation_m) noexcept {
  constexpr std::size_t kMax = kMaxFollowerDaemons * kMaxDaemonDrones;
  Vec3 fixed[kMax];
  std::size_t daemon[kMax] = {};
  std::size_t drone[kMax] = {};
  std::size_t m = 0;
  const double c = std::cos(yaw), s = std::sin(yaw);
  const std::size_t n_s = std::min(samples.size(), kMaxFollowerDaemons);
  for (std::size_t k = 0; k < n_s; ++k) {
    const FollowerSample& f = samples[k];
    if (f.receive_ns <= 0) continue;  // never heard: nothing known
    const double age = t - follower_sample_time(f);
    if (age > kSilentDown_s) continue;  // its drones are down
    if (age <= kFollowerTimeout_s && (f.formup_wait || f.formup_held)) continue;  // with it
    for (std::size_t j = 0; j < std::min(f.n, kMaxDaemonDrones); ++j) {
      const FollowerDrone& d = f.drone[j];
      if (!d.active && !d.airborne) continue;  // on the ground (a retired one landing counts)
      fixed[m] = Vec3(from.x() + c * d.lx - s * d.ly, from.y() + s * d.lx + c * d.ly, 0.0);
      daemon[m] = k;
      drone[m++] = j;
    }
  }
  const Vec3 a(from.x(), from.y(), 0.0);
  const Vec3 b(to.x(), to.y(), 0.0);
  const JoinClearance j = check_join(std::span(&a, 1), std::span(&b, 1),
                                     std::span<const Vec3>(fixed, m), min_separation_m);
  LeaderWay w;
  w.clear = j.clear;
  w.distance_m = j.distance_m;
  if (!j.clear && j.point >= 0) {
    const auto p = static_cast<std::size_t>(j.point);
    w.named = true;
    w.daemon = daemon[p];
    w.drone = drone[p];
    w.age_s = t - follower_sample_time(samples[w.daemon]);
  }
  return w;
}

}  // namespace skein::core
