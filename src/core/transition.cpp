#include "skein/core/transition.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <random>

#include "skein/core/geometry.hpp"

namespace skein::core {
namespace {

constexpr double kTolerance = 1e-4;  // m: what the sampled check may miss in the worst case
constexpr double kMaxJerkAccel = 5.7735026918962584;  // max |s''| = 10 / sqrt(3)
constexpr double kMaxJerkRate = 1.875;                // max |s'| = s'(1/2)

double clamp01(double x) noexcept {
  return x < 0.0 ? 0.0 : (x > 1.0 ? 1.0 : x);
}

// The bump profile b(tau) in [0, 1] and its tau-derivatives.
double bump_shape(double tau, double r) noexcept {
  if (tau <= 0.0 || tau >= 1.0) return 0.0;
  if (tau < r) return min_jerk(tau / r);
  if (tau > 1.0 - r) return min_jerk((1.0 - tau) / r);
  return 1.0;
}
double bump_rate(double tau, double r) noexcept {
  if (tau <= 0.0 || tau >= 1.0) return 0.0;
  if (tau < r) return min_jerk_rate(tau / r) / r;
  if (tau > 1.0 - r) return -min_jerk_rate((1.0 - tau) / r) / r;
  return 0.0;
}

Vec3 point(const Slot& s) {
  return Vec3(s.lx, s.ly, s.dz);
}

bool finite(const Slot& s) {
  return std::isfinite(s.lx) && std::isfinite(s.ly) && std::isfinite(s.dz) && std::isfinite(s.dyaw);
}

// Bounds used for the between-samples margin.
double max_accel(const SlotPath& p) {
  const double T = p.duration;
  return kMaxJerkAccel * ((point(p.end) - point(p.start)).norm() / (T * T) +
                          std::abs(p.bump) / (p.bump_ramp * p.bump_ramp * T * T));
}

// The box a path never leaves: min_jerk keeps it on the segment start -> end, and its bump adds
// between 0 and `bump` to dz; with its peak speed and acceleration. The gap between two paths'
// boxes is a lower bound of their distance at every time, so a pair whose boxes are apart needs
// no sampling (a large fleet's switch: most pairs are far apart, and sampling all n^2 / 2 of them
// is what made a 1000-drone plan slow).
struct Box {
  Vec3 lo, hi;
  double speed = 0, accel = 0;
};
Box bounds(const SlotPath& p) {
  const Vec3 a = point(p.start), b = point(p.end);
  Box x{a.cwiseMin(b), a.cwiseMax(b)};
  x.lo.z() += std::min(0.0, p.bump);
  x.hi.z() += std::max(0.0, p.bump);
  x.speed = kMaxJerkRate * ((b - a).norm() + std::abs(p.bump) / p.bump_ramp) / p.duration;
  x.accel = max_accel(p);
  return x;
}
double gap(const Box& a, const Box& b) {
  return (a.lo - b.hi).cwiseMax(b.lo - a.hi).cwiseMax(Vec3::Zero()).norm();
}
// True when check_pair(a, b, ..., dt, limit) cannot fail: its bound at any sample is at least
// the gap minus |v_rel| dt / 2 minus the acceleration margin (A_a + A_b) dt^2 / 8.
bool apart(const Box& a, const Box& b, double limit, double dt) {
  const double margin = (a.speed + b.speed) * dt / 2 + (a.accel + b.accel) * dt * dt / 8;
  return gap(a, b) > limit + margin + kTolerance;
}

// A stationary body at the leader-frame origin.
SlotPath leader_path() {
  SlotPath p;
  p.duration = 1.0;
  return p;
}

// Minimum sampled separation between two paths over [0, horizon], minus nothing; `ok` false
// when some sample is closer than `limit` plus the motion margin around it.
struct PairCheck {
  double min_distance = std::numeric_limits<double>::infinity();
  bool ok = true;
};

PairCheck check_pair(const SlotPath& a, const SlotPath& b, double horizon, double dt,
                     double limit) {
  PairCheck r;
  const double acc = max_accel(a) + max_accel(b);
  const int steps = static_cast<int>(std::ceil(horizon / dt));
  for (int k = 0; k <= steps; ++k) {
    const double t = std::min(k * dt, horizon);
    const Vec3 pa = point(sample(a, t)), pb = point(sample(b, t));
    const double d = (pa - pb).norm();
    r.min_distance = std::min(r.min_distance, d);
    // Between samples: within +-dt/2 of t the relative position r stays within
    // (A_a + A_b) dt^2/8 of the line r(t) + v_rel s (A: each body's acceleration bound), so the
    // distance is at least the line's closest approach to the origin minus that.
    const Vec3 v = sample_velocity(a, t) - sample_velocity(b, t);
    const Vec3 rel = pa - pb;
    double s_star = 0.0;
    if (v.squaredNorm() > 0.0) s_star = std::clamp(-rel.dot(v) / v.squaredNorm(), -dt / 2, dt / 2);
    const double lower = (rel + v * s_star).norm() - acc * dt * dt / 8;
    if (lower + kTolerance < limit) r.ok = false;
  }
  return r;
}

struct Candidate {
  double delay;
  double bump;
  double cost;
};

}  // namespace

double min_jerk(double tau) noexcept {
  const double t = clamp01(tau);
  return t * t * t * (10.0 + t * (-15.0 + 6.0 * t));
}
double min_jerk_rate(double tau) noexcept {
  const double t = clamp01(tau);
  return 30.0 * t * t * (1.0 - t) * (1.0 - t);
}
double min_jerk_accel(double tau) noexcept {
  const double t = clamp01(tau);
  return 60.0 * t * (1.0 - t) * (1.0 - 2.0 * t);
}

Slot sample(const SlotPath& p, double t) noexcept {
  if (!(p.duration > 0.0) || !std::isfinite(t)) return p.start;
  const double tau = clamp01((t - p.delay) / p.duration);
  const double s = min_jerk(tau);
  Slot out;
  out.lx = p.start.lx + (p.end.lx - p.start.lx) * s;
  out.ly = p.start.ly + (p.end.ly - p.start.ly) * s;
  out.dz = p.start.dz + (p.end.dz - p.start.dz) * s + p.bump * bump_shape(tau, p.bump_ramp);
  out.dyaw = p.start.dyaw + wrap_angle(p.end.dyaw - p.start.dyaw) * s;
  if (tau >= 1.0) out.dyaw = p.end.dyaw;
  return out;
}

Vec3 sample_velocity(const SlotPath& p, double t) noexcept {
  if (!(p.duration > 0.0) || !std::isfinite(t)) return Vec3::Zero();
  const double tau = (t - p.delay) / p.duration;
  if (tau <= 0.0 || tau >= 1.0) return Vec3::Zero();
  const double ds = min_jerk_rate(tau) / p.duration;
  Vec3 v = (point(p.end) - point(p.start)) * ds;
  v.z() += p.bump * bump_rate(tau, p.bump_ramp) / p.duration;
  return v;
}

std::size_t sample(const TransitionPlan& plan, double t, std::span<Slot> out) noexcept {
  const std::size_t n = std::min(out.size(), plan.paths.size());
  for (std::size_t i = 0; i < n; ++i) out[i] = sample(plan.paths[i], t);
  return n;
}

double min_separation_along(const TransitionPlan& plan, double dt, bool include_leader) {
  if (!(dt > 0.0) || !std::isfinite(dt)) dt = 0.01;
  double horizon = 0.0;
  for (const SlotPath& p : plan.paths) horizon = std::max(horizon, p.end_time());
  const SlotPath leader = leader_path();
  std::vector<Box> box(plan.paths.size());
  for (std::size_t i = 0; i < box.size(); ++i) box[i] = bounds(plan.paths[i]);
  const Box leader_box = bounds(leader);
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < plan.paths.size(); ++i) {
    if (include_leader && gap(box[i], leader_box) < best) {
      best = std::min(best, check_pair(plan.paths[i], leader, horizon, dt, 0.0).min_distance);
    }
    for (std::size_t j = i + 1; j < plan.paths.size(); ++j) {
      if (gap(box[i], box[j]) >= best) continue;  // never closer than the best pair so far
      best =
          std::min(best, check_pair(plan.paths[i], plan.paths[j], horizon, dt, 0.0).min_distance);
    }
  }
  return best;
}

TransitionPlan plan_transition(const std::vector<Slot>& start, const std::vector<Slot>& end,
                               const TransitionOptions& o) {
  TransitionPlan plan;
  if (start.size() != end.size()) {
    plan.error = "transition: " + std::to_string(start.size()) + " start slots but " +
                 std::to_string(end.size()) + " end slots";
    return plan;
  }
  if (!(o.duration > 0.0) || !std::isfinite(o.duration) || !(o.min_separation > 0.0) ||
      !std::isfinite(o.min_separation) || !(o.sample_dt > 0.0) || !std::isfinite(o.sample_dt) ||
      !(o.bump_ramp > 0.0) || !(o.bump_ramp <= 0.5) || !(o.max_bump >= 0.0) ||
      !std::isfinite(o.max_bump) || !(o.bump_step >= 0.0) || !std::isfinite(o.bump_step) ||
      !(o.max_delay >= 0.0) || !std::isfinite(o.max_delay)) {
    plan.error =
        "transition: options need duration, min_separation, sample_dt > 0, bump_ramp in (0, 0.5], "
        "max_bump, bump_step, max_delay >= 0 (all finite)";
    return plan;
  }
  for (std::size_t i = 0; i < start.size(); ++i) {
    if (!finite(start[i]) || !finite(end[i])) {
      plan.error = "transition: follower " + std::to_string(i + 1) + " has a non-finite slot";
      return plan;
    }
  }
  const std::size_t n = start.size();
  const double T = o.duration, limit = o.min_separation, dt = o.sample_dt;
  const double step = o.bump_step > 0.0 ? o.bump_step : limit;
  const double max_delay = o.max_delay > 0.0 ? o.max_delay : 3.0 * T;

  std::vector<SlotPath> base(n);
  for (std::size_t i = 0; i < n; ++i) {
    base[i].start = start[i];
    base[i].end = end[i];
    base[i].duration = T;
    base[i].bump_ramp = o.bump_ramp;
  }

  // Candidates (delay, bump), cheapest first: a delay of one duration costs as much as one bump
  // step; ties prefer no bump.
  std::vector<Candidate> cands;
  const double delays[] = {0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 2.0, 2.5, 3.0, 4.0};
  for (int b = 0; b * step <= o.max_bump + 1e-12; ++b) {
    for (double d : delays) {
      if (d * T > max_delay + 1e-12) continue;
      cands.push_back({d * T, b * step, d + b});
    }
  }
  std::stable_sort(cands.begin(), cands.end(), [](const Candidate& x, const Candidate& y) {
    return x.cost != y.cost ? x.cost < y.cost : x.bump < y.bump;
  });
  const double horizon_max = max_delay + T;
  const SlotPath leader = leader_path();
  const Box leader_box = bounds(leader);

  // Prioritised planning in a given order; true when every follower found a candidate.
  auto plan_in_order = [&](const std::vector<std::size_t>& order, std::vector<SlotPath>& paths) {
    paths = base;
    std::vector<std::size_t> done;
    std::vector<Box> done_box(base.size());
    for (std::size_t i : order) {
      bool placed = false;
      for (const Candidate& c : cands) {
        SlotPath p = base[i];
        p.delay = c.delay;
        p.bump = c.bump;
        bool ok = true;
        const Box pb = bounds(p);
        if (o.include_leader && !apart(pb, leader_box, limit, dt))
          ok = check_pair(p, leader, horizon_max, dt, limit).ok;
        for (std::size_t j : done) {
          if (!ok) break;
          if (apart(pb, done_box[j], limit, dt)) continue;
          ok = check_pair(p, paths[j], horizon_max, dt, limit).ok;
        }
        if (ok) {
          paths[i] = p;
          done_box[i] = pb;
          placed = true;
          break;
        }
      }
      if (!placed) return false;
      done.push_back(i);
    }
    return true;
  };

  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::vector<std::vector<std::size_t>> orders{order};
  // Longest move first, then a few deterministic shuffles.
  std::vector<std::size_t> longest = order;
  std::stable_sort(longest.begin(), longest.end(), [&](std::size_t a, std::size_t b) {
    return (point(end[a]) - point(start[a])).norm() > (point(end[b]) - point(start[b])).norm();
  });
  orders.push_back(longest);
  std::mt19937 rng(12345);
  for (int k = 0; k < 24 && n > 2; ++k) {
    std::shuffle(order.begin(), order.end(), rng);
    orders.push_back(order);
  }

  std::vector<SlotPath> paths;
  for (const auto& ord : orders) {
    if (plan_in_order(ord, paths)) {
      plan.paths = paths;
      plan.feasible = true;
      break;
    }
  }
  if (!plan.feasible) plan.paths = base;
  for (const SlotPath& p : plan.paths)
    plan.total_duration = std::max(plan.total_duration, p.end_time());
  plan.min_separation = min_separation_along(plan, dt, o.include_leader);
  if (!plan.feasible) {
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "transition: no conflict-free switch found within %.2f s delay and %.2f m "
                  "bump (unstaggered minimum separation %.3f m < %.3f m)",
                  max_delay, o.max_bump, plan.min_separation, limit);
    plan.error = buf;
  }
  return plan;
}

}  // namespace skein::core
