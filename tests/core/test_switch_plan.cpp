// core::plan_switch: assignment -> transition -> speed-limited duration (core/switch_plan.hpp).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>

#include "skein/core/switch_plan.hpp"

using namespace skein;

TEST_CASE("switch planner: a long switch is slowed so no path peaks above max_speed_mps") {
  // One follower far out on a V arm goes to the tail of a long column: 5 m in the leader frame.
  auto req = std::make_unique<core::PlanRequest>();
  req->n = 2;
  req->drone[0] = 1;
  req->drone[1] = 2;
  req->start[0] = core::Slot{-0.9, 0.9, 0, 0};
  req->start[1] = core::Slot{-3.0, -3.0, 0, 0};
  req->m = 2;
  req->target[0] = core::Slot{-0.9, 0, 0, 0};
  req->target[1] = core::Slot{-7.0, 0, 0, 0};
  req->assign = false;  // keep the order: follower k -> target k
  req->duration_s = 3.0;
  req->min_separation_m = 0.5;
  for (const double vmax : {0.0, 2.0, 1.0, 0.5}) {
    req->max_speed_mps = vmax;
    const auto res = std::make_unique<core::PlanResult>(core::plan_switch(*req));
    INFO("max_speed_mps " << vmax << ": " << res->reason);
    REQUIRE(res->feasible);
    double peak = 0;  // sampled peak leader-frame speed over every path
    for (std::size_t k = 0; k < res->n; ++k)
      for (double t = 0; t <= res->total_duration_s; t += 0.01)
        peak = std::max(peak, core::sample_velocity(res->path[k], t).norm());
    const double d = std::hypot(-7.0 + 3.0, 0.0 + 3.0);  // the long path: 5 m
    if (vmax == 0.0) {
      CHECK(res->path[1].duration == Approx(3.0));  // no limit: the configured time
      CHECK(peak == Approx(1.875 * d / 3.0).epsilon(0.01));
    } else {
      CHECK(res->path[1].duration == Approx(std::max(3.0, 1.875 * d / vmax)));
      CHECK(peak <= vmax + 1e-3);
    }
  }
}

TEST_CASE("switch plan: assignment sends each follower to its nearest slot, paths end there") {
  auto req = std::make_unique<core::PlanRequest>();
  req->op_id = 7;
  req->formation = 2;
  req->n = 2;
  req->drone[0] = 3;
  req->drone[1] = 5;
  // follower 0 is at the far slot's place, follower 1 at the near one's: assignment crosses them
  req->start[0] = core::Slot{-2.0, 0, 0, 0};
  req->start[1] = core::Slot{-1.0, 0, 0, 0};
  for (int k = 0; k < 2; ++k) {
    req->current[k][0] = req->start[k].lx;
    req->current[k][1] = req->start[k].ly;
  }
  req->m = 2;
  req->target[0] = core::Slot{-1.0, 1.0, 0, 0};
  req->target[1] = core::Slot{-2.0, 1.0, 0, 0};
  const auto res = std::make_unique<core::PlanResult>(core::plan_switch(*req));
  INFO(res->reason);
  REQUIRE(res->feasible);
  CHECK(res->op_id == 7);
  CHECK(res->formation == 2);
  REQUIRE(res->n == 2);
  CHECK(res->drone[0] == 3);
  CHECK(res->drone[1] == 5);
  CHECK(res->path[0].end.lx == Approx(-2.0));  // straight sideways, no crossing
  CHECK(res->path[1].end.lx == Approx(-1.0));
  CHECK(res->path[0].start.lx == Approx(-2.0));
  CHECK(res->total_duration_s >= 3.0);
  CHECK(res->min_separation_m >= 0.5 - 1e-9);
  // without assignment follower k goes to target k
  req->start[0] = core::Slot{-1.0, 0, 0, 0};
  req->start[1] = core::Slot{-2.0, 0, 0, 0};
  req->assign = false;
  const auto fixed = std::make_unique<core::PlanResult>(core::plan_switch(*req));
  REQUIRE(fixed->feasible);
  CHECK(fixed->path[0].end.lx == Approx(-1.0));
  CHECK(fixed->path[1].end.lx == Approx(-2.0));
}

TEST_CASE("switch plan: impossible requests come back infeasible with the reason") {
  auto req = std::make_unique<core::PlanRequest>();
  req->n = 2;
  req->m = 1;
  auto res = std::make_unique<core::PlanResult>(core::plan_switch(*req));
  CHECK_FALSE(res->feasible);
  CHECK(std::string(res->reason) == "formation switch: 2 followers but the formation has 1 slots");
  req->n = core::kMaxDrones + 1;
  *res = core::plan_switch(*req);
  CHECK_FALSE(res->feasible);
  CHECK(std::string(res->reason) == "formation switch: too many followers");
  // two followers on one spot, targets too: no transition keeps 0.5 m
  req->n = 2;
  req->m = 2;
  req->target[0] = core::Slot{-1.0, 0, 0, 0};
  req->target[1] = core::Slot{-1.0, 0.1, 0, 0};
  *res = core::plan_switch(*req);
  CHECK_FALSE(res->feasible);
  CHECK(std::string(res->reason).rfind("no safe transition: ", 0) == 0);
}
