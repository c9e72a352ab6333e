// Formation-switch planning: assignment -> transition -> speed-limited duration (see
// switch_plan.hpp).
#include "skein/core/switch_plan.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <vector>

#include "skein/core/assignment.hpp"

namespace skein::core {

namespace {

// The slot each follower ends on: its assigned one, or target[k] without assignment.
std::vector<Slot> end_slots(const PlanRequest& req, const Assignment& a) {
  std::vector<Slot> end;
  for (std::size_t k = 0; k < req.n; ++k)
    end.push_back(req.target[req.assign ? static_cast<std::size_t>(a.slot_of[k]) : k]);
  return end;
}

// One duration for all paths (so they stay in step): the requested one, lengthened so that no
// minimum-jerk path peaks above max_speed_mps (a path of length D over T peaks at 1.875 D / T).
double switch_duration(const PlanRequest& req, const std::vector<Slot>& start,
                       const std::vector<Slot>& end) {
  double duration = req.duration_s > 0 ? req.duration_s : 3.0;
  if (req.max_speed_mps > 0)
    for (std::size_t k = 0; k < req.n; ++k) {
      const Slot& s0 = start[k];
      const Slot& s1 = end[k];
      const double d = std::hypot(s1.lx - s0.lx, s1.ly - s0.ly, s1.dz - s0.dz);
      duration = std::max(duration, 1.875 * d / req.max_speed_mps);
    }
  return duration;
}

}  // namespace

double fixed_clearance(const PlanResult& p, const double (*pts)[3], std::size_t m, double dt,
                       int* path, int* point) noexcept {
  double best = std::numeric_limits<double>::infinity();
  int bp = -1, bq = -1;
  const double step = dt > 0 ? dt : 0.01;
  const auto steps = static_cast<std::size_t>(std::ceil(p.total_duration_s / step));
  for (std::size_t s = 0; s <= steps; ++s) {
    const double t = std::min(p.total_duration_s, static_cast<double>(s) * step);
    for (std::size_t k = 0; k < p.n && k < kMaxDrones; ++k) {
      const Slot at = sample(p.path[k], t);
      for (std::size_t j = 0; j < m; ++j) {
        const double d = std::hypot(at.lx - pts[j][0], at.ly - pts[j][1], at.dz - pts[j][2]);
        if (d < best) {
          best = d;
          bp = static_cast<int>(k);
          bq = static_cast<int>(j);
        }
      }
    }
  }
  if (path != nullptr) *path = bp;
  if (point != nullptr) *point = bq;
  return best;
}

PlanResult plan_switch(const PlanRequest& req) noexcept {
  PlanResult res;
  res.op_id = req.op_id;
  res.formation = req.formation;
  try {
    if (req.n > kMaxDrones || req.m > kMaxDrones) {
      std::snprintf(res.reason, sizeof res.reason, "%s", "formation switch: too many followers");
      return res;
    }
    if (req.n > req.m) {
      std::snprintf(res.reason, sizeof res.reason,
                    "formation switch: %zu followers but the formation has %zu slots", req.n,
                    req.m);
      return res;
    }
    Formation target;
    target.slots.assign(req.target, req.target + req.m);
    std::vector<Vec3> current;
    for (std::size_t k = 0; k < req.n; ++k)
      current.emplace_back(req.current[k][0], req.current[k][1], req.current[k][2]);
    Assignment a;
    if (req.assign) a = assign_slots(current, target);
    if (!a.ok()) {
      std::snprintf(res.reason, sizeof res.reason, "slot assignment failed: %s", a.error.c_str());
      return res;
    }
    const std::vector<Slot> start(req.start, req.start + req.n);
    const std::vector<Slot> end = end_slots(req, a);
    TransitionOptions opt;
    opt.duration = switch_duration(req, start, end);
    opt.min_separation = req.min_separation_m;
    const TransitionPlan plan = plan_transition(start, end, opt);
    if (!plan.feasible) {
      std::snprintf(res.reason, sizeof res.reason, "no safe transition: %s", plan.error.c_str());
      return res;
    }
    res.n = req.n;
    for (std::size_t k = 0; k < req.n; ++k) {
      res.drone[k] = req.drone[k];
      res.path[k] = plan.paths[k];
    }
    res.total_duration_s = plan.total_duration;
    res.min_separation_m = plan.min_separation;
    res.feasible = true;
    if (req.n_fixed > 0) {
      int path = -1, point = -1;
      res.fixed_clearance_m = fixed_clearance(
          res, req.fixed, std::min(req.n_fixed, kMaxFixedPoints), 0.01, &path, &point);
      if (res.fixed_clearance_m < req.min_separation_m) {
        res.conflict_path = path;
        res.conflict_point = point;
      }
    }
  } catch (const std::exception& e) {
    std::snprintf(res.reason, sizeof res.reason, "formation switch planning failed: %s", e.what());
  }
  return res;
}

}  // namespace skein::core
