#include "skein/core/trajectory.hpp"

#include <algorithm>
#include <cmath>

#include "skein/core/transition.hpp"

namespace skein::core {
namespace {

constexpr double kMinRamp = 0.05;  // s: ramp_s below this (or non-finite) is raised to it

double ramp_of(const TrajectorySpec& s) noexcept {
  return std::isfinite(s.ramp_s) && s.ramp_s > kMinRamp ? s.ramp_s : kMinRamp;
}

// Integral of min_jerk over [0, u] (u in [0, 1]): 2.5 u^4 - 3 u^5 + u^6.
double min_jerk_integral(double u) noexcept {
  const double u4 = u * u * u * u;
  return u4 * (2.5 + u * (-3.0 + u));
}

// A phase that starts at rest and whose rate rises smoothly to `rate` over `ramp` seconds.
struct Phase {
  double value, rate, accel;
};
Phase ramped_phase(double rate, double ramp, double t) noexcept {
  if (t >= ramp) return {rate * (ramp / 2.0 + (t - ramp)), rate, 0.0};
  const double u = t / ramp;
  return {rate * ramp * min_jerk_integral(u), rate * min_jerk(u), rate * min_jerk_rate(u) / ramp};
}

// Distance along a rest-to-rest segment of length L at time t, speed limit v, ramp r:
// speed = v_peak * s(t/r) up, cruise, mirrored down.
struct Progress {
  double distance, speed, total_time, accel = 0.0;
};
Progress segment(double L, double v, double r, double t) noexcept {
  double vp = v, tc = L / v - r;  // cruise time at full speed
  if (tc < 0.0) {
    vp = L / r;  // too short to reach the limit: two ramps meet in the middle
    tc = 0.0;
  }
  const double total = 2.0 * r + tc;
  if (t <= 0.0) return {0.0, 0.0, total};
  if (t >= total) return {L, 0.0, total};
  if (t < r)
    return {vp * r * min_jerk_integral(t / r), vp * min_jerk(t / r), total,
            vp * min_jerk_rate(t / r) / r};
  if (t <= r + tc) return {vp * r / 2.0 + vp * (t - r), vp, total};
  const double td = total - t;  // time left, mirrored
  return {L - vp * r * min_jerk_integral(td / r), vp * min_jerk(td / r), total,
          -vp * min_jerk_rate(td / r) / r};
}

bool usable(const Vec3& v) noexcept {
  return v.allFinite();
}

TrajectoryPoint at_rest(const Vec3& p, double yaw) noexcept {
  TrajectoryPoint out;
  out.position = p;
  out.yaw = std::isfinite(yaw) ? wrap_angle(yaw) : 0.0;
  return out;
}

TrajectoryPoint waypoints(const TrajectorySpec& s, double t) noexcept {
  const std::size_t n = s.waypoints.size();
  if (n == 0) return at_rest(s.center, s.yaw);
  const double v = std::abs(s.speed);
  if (n == 1 || !(v > 0.0) || !std::isfinite(v)) return at_rest(s.waypoints[0], s.yaw);
  const double r = ramp_of(s);
  double heading = s.yaw;
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const Vec3& a = s.waypoints[i];
    const Vec3& b = s.waypoints[i + 1];
    const Vec3 d = b - a;
    const double L = d.norm();
    if (!std::isfinite(L)) return at_rest(a, s.yaw);
    if (L < 1e-9) continue;
    const Vec3 dir = d / L;
    if (d.head<2>().norm() > 1e-9) heading = std::atan2(d.y(), d.x());
    const Progress p = segment(L, v, r, t);
    if (t < p.total_time) {
      TrajectoryPoint out;
      out.position = a + dir * p.distance;
      out.velocity = dir * p.speed;
      out.acceleration = dir * p.accel;
      out.yaw = wrap_angle(s.yaw_along_path ? heading : s.yaw);
      return out;
    }
    t -= p.total_time;
  }
  return at_rest(s.waypoints[n - 1], s.yaw_along_path ? heading : s.yaw);
}

TrajectoryPoint circle(const TrajectorySpec& s, double t) noexcept {
  const double R = s.radius;
  if (!(R > 0.0) || !std::isfinite(R) || !std::isfinite(s.speed) || s.speed == 0.0) {
    return at_rest(s.center + Vec3(std::isfinite(R) && R > 0 ? R : 0.0, 0, 0), s.yaw);
  }
  const Phase ph = ramped_phase(s.speed / R, ramp_of(s), t);
  const double c = std::cos(ph.value), sn = std::sin(ph.value);
  TrajectoryPoint out;
  out.position = s.center + Vec3(R * c, R * sn, 0.0);
  out.velocity = Vec3(-R * sn, R * c, 0.0) * ph.rate;
  out.acceleration =
      Vec3(-R * sn, R * c, 0.0) * ph.accel - Vec3(R * c, R * sn, 0.0) * (ph.rate * ph.rate);
  if (s.yaw_along_path) {
    out.yaw = wrap_angle(ph.value + (s.speed > 0 ? M_PI / 2 : -M_PI / 2));
    out.yaw_rate = ph.rate;
  } else {
    out.yaw = wrap_angle(s.yaw);
  }
  return out;
}

TrajectoryPoint figure8(const TrajectorySpec& s, double t) noexcept {
  const double a = s.radius;
  if (!(a > 0.0) || !std::isfinite(a) || !std::isfinite(s.speed) || s.speed == 0.0) {
    return at_rest(s.center, s.yaw);
  }
  const Phase ph = ramped_phase(s.speed / (a * std::sqrt(2.0)), ramp_of(s), t);
  const double th = ph.value, c = std::cos(th), sn = std::sin(th);
  const double c2 = std::cos(2 * th), s2 = std::sin(2 * th);
  // p(theta) = a (sin th, sin th cos th) = a (sin th, sin(2 th) / 2)
  const Vec3 dp(a * c, a * c2, 0.0);            // dp/dtheta
  const Vec3 ddp(-a * sn, -2.0 * a * s2, 0.0);  // d2p/dtheta2
  TrajectoryPoint out;
  out.position = s.center + Vec3(a * sn, a * s2 / 2.0, 0.0);
  out.velocity = dp * ph.rate;
  out.acceleration = dp * ph.accel + ddp * (ph.rate * ph.rate);
  if (s.yaw_along_path) {
    const double sign = s.speed > 0 ? 1.0 : -1.0;  // travel direction along the tangent
    out.yaw = std::atan2(sign * dp.y(), sign * dp.x());
    const double curvature_rate =
        (dp.x() * ddp.y() - dp.y() * ddp.x()) / dp.head<2>().squaredNorm();
    out.yaw_rate = curvature_rate * ph.rate;
  } else {
    out.yaw = wrap_angle(s.yaw);
  }
  return out;
}

}  // namespace

TrajectoryPoint sample(const TrajectorySpec& spec, double t) noexcept {
  if (!std::isfinite(t) || t < 0.0) t = 0.0;
  if (!usable(spec.center)) return TrajectoryPoint{};
  switch (spec.kind) {
    case TrajectoryKind::hover:
      return at_rest(spec.center, spec.yaw);
    case TrajectoryKind::waypoints:
      for (const Vec3& w : spec.waypoints) {
        if (!usable(w)) return at_rest(spec.center, spec.yaw);
      }
      return waypoints(spec, t);
    case TrajectoryKind::circle:
      return circle(spec, t);
    case TrajectoryKind::figure8:
      return figure8(spec, t);
  }
  return at_rest(spec.center, spec.yaw);
}

double duration(const TrajectorySpec& spec) noexcept {
  if (spec.kind != TrajectoryKind::waypoints || spec.waypoints.size() < 2) return 0.0;
  const double v = std::abs(spec.speed);
  if (!(v > 0.0) || !std::isfinite(v)) return 0.0;
  double total = 0.0;
  for (std::size_t i = 0; i + 1 < spec.waypoints.size(); ++i) {
    const double L = (spec.waypoints[i + 1] - spec.waypoints[i]).norm();
    if (std::isfinite(L) && L >= 1e-9) total += segment(L, v, ramp_of(spec), 0.0).total_time;
  }
  return total;
}

}  // namespace skein::core
