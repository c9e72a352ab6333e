// The external leader reference as a timed path (see reference_path.hpp).
#include "skein/core/reference_path.hpp"

#include <algorithm>
#include <cmath>

#include "skein/core/geometry.hpp"

namespace skein::core {

const char* validate_path(const ReferencePath& p) noexcept {
  if (p.count == 0) return "the path has no poses";
  if (p.count > kMaxPathPoses) return "the path has more poses than the cap (256)";
  for (std::uint32_t k = 0; k < p.count; ++k) {
    const PathPose& q = p.poses[k];
    if (!std::isfinite(q.x) || !std::isfinite(q.y) || !std::isfinite(q.z) || !std::isfinite(q.yaw))
      return "a pose has a non-finite position or yaw";
    if (k > 0 && q.t_ns <= p.poses[k - 1].t_ns)
      return "the poses' stamps do not strictly increase (unsorted or duplicate)";
  }
  return nullptr;
}

ReferenceSample sample_path(const ReferencePath& p, std::int64_t now_ns) noexcept {
  ReferenceSample r;
  if (validate_path(p) != nullptr) return r;
  const PathPose* first = p.poses;
  const PathPose* last = p.poses + (p.count - 1);
  r.seq = p.seq;
  r.receive_ns = std::min(now_ns, last->t_ns);
  const PathPose* at = nullptr;
  if (now_ns <= first->t_ns) at = first;
  if (now_ns >= last->t_ns) at = last;
  if (at != nullptr) {
    r.x = at->x;
    r.y = at->y;
    r.z = at->z;
    r.yaw = at->yaw;
    return r;
  }
  // The segment [k, k+1] holding now: the first pose stamped after now, and the one before it.
  const PathPose* b = std::upper_bound(
      first, last + 1, now_ns, [](std::int64_t t, const PathPose& q) { return t < q.t_ns; });
  const PathPose* a = b - 1;
  const double f = static_cast<double>(now_ns - a->t_ns) / static_cast<double>(b->t_ns - a->t_ns);
  r.x = a->x + f * (b->x - a->x);
  r.y = a->y + f * (b->y - a->y);
  r.z = a->z + f * (b->z - a->z);
  r.yaw = wrap_angle(a->yaw + f * wrap_angle(b->yaw - a->yaw));
  return r;
}

ReferenceSample choose_reference(const ReferenceSample& pose, const ReferencePath* path,
                                 std::int64_t now_ns) noexcept {
  if (path == nullptr || path->count == 0 || path->receive_ns < pose.receive_ns) return pose;
  return sample_path(*path, now_ns);
}

}  // namespace skein::core
