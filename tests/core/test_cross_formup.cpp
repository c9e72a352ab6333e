// The form-up across daemons, the pure part (core/cross_switch.hpp, core/switch_plan.hpp): A's
// ONE form-up plan over its own follower and a follower daemon's drones (add_remote_followers
// with formup) keeps the min separation between all of them, on a sweep of start layouts where
// the two daemons' own form-ups (each daemon planning its drones alone, as before) cross; and
// formup_ready, A's rule for when it may plan.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "skein/core/cross_switch.hpp"

using namespace skein::core;

namespace {

constexpr double kMinSep = 0.5;

// A's own follower (drone index 1) as FormationSwitch::fill_followers writes a form-up: from
// where it is (lx, ly) at its slot's height to its own slot.
void add_own(PlanRequest& q, double lx, double ly, const Slot& slot) {
  q.drone[q.n] = 1;
  q.start[q.n] = Slot{lx, ly, slot.dz, slot.dyaw};
  q.current[q.n][0] = lx;
  q.current[q.n][1] = ly;
  q.current[q.n][2] = slot.dz;
  q.target[q.n] = slot;
  ++q.n;
}

PlanRequest formup_request() {
  PlanRequest q;
  q.assign = false;  // a form-up: each to its own slot
  q.duration_s = 3.0;
  q.min_separation_m = kMinSep;
  return q;
}

// B (lab-b) with its two drones: where they are and their slots.
FollowerSample lab_b(const Slot (&at)[2], const Slot (&slot)[2]) {
  FollowerSample s;
  std::snprintf(s.daemon_id, sizeof s.daemon_id, "lab-b");
  s.receive_ns = 1'000'000'000;
  s.formup_wait = true;
  s.n = 2;
  for (std::size_t i = 0; i < 2; ++i) {
    std::snprintf(s.drone[i].name, sizeof s.drone[i].name, "uav%zu", i + 3);
    s.drone[i].lx = at[i].lx;
    s.drone[i].ly = at[i].ly;
    s.drone[i].dz = 0.05;  // a little off its slot's height: the plan starts at the slot's
    s.drone[i].slot = slot[i];
    s.drone[i].active = true;
  }
  return s;
}

// The least distance between any two paths of `plans` flown together from t = 0.
double min_pair(const std::vector<const PlanResult*>& plans) {
  double T = 0;
  for (const PlanResult* p : plans) T = std::max(T, p->total_duration_s);
  double m = std::numeric_limits<double>::infinity();
  for (double t = 0; t <= T + 1e-9; t += 0.005) {
    std::vector<Slot> at;
    for (const PlanResult* p : plans)
      for (std::size_t k = 0; k < p->n; ++k) at.push_back(sample(p->path[k], t));
    for (std::size_t i = 0; i < at.size(); ++i)
      for (std::size_t j = i + 1; j < at.size(); ++j)
        m = std::min(m, std::hypot(at[i].lx - at[j].lx, at[i].ly - at[j].ly, at[i].dz - at[j].dz));
  }
  return m;
}

}  // namespace

TEST_CASE("cross formup: one plan over both daemons keeps the separation where theirs cross") {
  int crossing = 0;
  for (const double d : {0.8, 1.0, 1.5})
    for (const double off : {-0.2, 0.0, 0.2})
      for (const double dz : {0.0, 0.3}) {
        CAPTURE(d, off, dz);
        // A's uav2 from (-1, -d) to (-1, d); B's uav3 the other way round, `off` behind;
        // B's uav4 further back, across too.
        const Slot own_slot{-1.0, d, dz, 0};
        const Slot b_at[2] = {Slot{-1.0 + off, d, 0, 0}, Slot{-2.2, d, 0, 0}};
        const Slot b_slot[2] = {Slot{-1.0 + off, -d, dz, 0}, Slot{-2.2, -d, 0, 0}};
        const FollowerSample b = lab_b(b_at, b_slot);
        const FollowerSample samples[1] = {b};
        char why[160] = {};

        // As before: each daemon plans its own drones alone.
        PlanRequest qa = formup_request();
        add_own(qa, -1.0, -d, own_slot);
        qa.m = qa.n;
        PlanRequest qb = formup_request();
        REQUIRE(add_remote_followers(qb, samples, 0, why, sizeof why, true));
        qb.m = qb.n;
        const PlanResult pa = plan_switch(qa), pb = plan_switch(qb);
        REQUIRE(pa.feasible);
        REQUIRE(pb.feasible);
        const double apart = min_pair({&pa, &pb});
        CAPTURE(apart);
        CHECK(apart < kMinSep);  // the two daemons' own form-ups cross
        crossing += apart < kMinSep ? 1 : 0;

        // A's joint plan: its follower, then B's drones (indices from remote_index(n = 2)).
        PlanRequest q = formup_request();
        add_own(q, -1.0, -d, own_slot);
        REQUIRE(add_remote_followers(q, samples, 2, why, sizeof why, true));
        q.m = q.n;
        REQUIRE(q.n == 3);
        CHECK(q.drone[1] == remote_index(2, 0, 0));
        CHECK(q.drone[2] == remote_index(2, 0, 1));
        const PlanResult p = plan_switch(q);
        CAPTURE(p.reason);
        REQUIRE(p.feasible);
        CHECK(p.min_separation_m >= kMinSep - 1e-4);
        CHECK(min_pair({&p}) >= kMinSep - 1e-3);
        // Each from where it is, at its slot's height, to its own slot (no assignment).
        for (std::size_t k = 0; k < 3; ++k) {
          const Slot want = k == 0 ? own_slot : b_slot[k - 1];
          const Slot from = k == 0 ? Slot{-1.0, -d, dz, 0}
                                   : Slot{b_at[k - 1].lx, b_at[k - 1].ly, b_slot[k - 1].dz, 0};
          CAPTURE(k);
          CHECK(p.path[k].end.lx == want.lx);
          CHECK(p.path[k].end.ly == want.ly);
          CHECK(p.path[k].end.dz == want.dz);
          CHECK(p.path[k].start.lx == from.lx);
          CHECK(p.path[k].start.ly == from.ly);
          CHECK(p.path[k].start.dz == from.dz);
        }
        // B's part of it, shared and taken back: B flies exactly these paths.
        SharedSwitch sw;
        share_plan(p, samples, 2, 1, "tri", sw);
        REQUIRE(sw.n == 2);
        CHECK(std::string(sw.name[0]) == "uav3");
        CHECK(sw.path[0].end.ly == -d);
        CHECK(sw.path[1].delay == p.path[2].delay);
        CHECK(sw.path[1].bump == p.path[2].bump);
      }
  CHECK(crossing == 18);
}

TEST_CASE("cross formup: a switch's remote drones keep their slots as starts and no targets") {
  // formup false (a switch) is unchanged: start = the commanded slot, current = measured.
  const Slot at[2] = {Slot{-1.2, 0.9, 0, 0}, Slot{-2.1, 1.1, 0, 0}};
  const Slot slot[2] = {Slot{-1, 1, 0.2, 0.1}, Slot{-2, 1, 0, 0}};
  const FollowerSample samples[1] = {lab_b(at, slot)};
  PlanRequest q;
  char why[160] = {};
  REQUIRE(add_remote_followers(q, samples, 4, why, sizeof why));
  REQUIRE(q.n == 2);
  CHECK(q.start[0].lx == -1);
  CHECK(q.start[0].dz == 0.2);
  CHECK(q.current[0][0] == -1.2);
  CHECK(q.current[0][2] == 0.05);
  CHECK(q.target[0].lx == 0);  // untouched
  PlanRequest f;
  REQUIRE(add_remote_followers(f, samples, 4, why, sizeof why, true));
  CHECK(f.start[0].lx == -1.2);
  CHECK(f.start[0].ly == 0.9);
  CHECK(f.start[0].dz == 0.2);
  CHECK(f.start[0].dyaw == 0.1);
  CHECK(f.current[0][2] == 0.2);
  CHECK(f.target[0].lx == -1);
  CHECK(f.target[1].lx == -2);
}

TEST_CASE("cross formup: A may plan once every listed daemon is fresh and waits or has no drone") {
  const Slot at[2] = {Slot{-1, 1, 0, 0}, Slot{-2, 1, 0, 0}};
  const FollowerSample waiting = lab_b(at, at);  // received at 1 s
  FollowerSample not_yet = waiting;
  not_yet.formup_wait = false;
  FollowerSample empty = not_yet;
  empty.n = 0;
  FollowerSample silent;
  for (const double t : {1.5, 3.5})
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b) {
        const FollowerSample kinds[4] = {waiting, not_yet, empty, silent};
        const FollowerSample s[2] = {kinds[a], kinds[b]};
        const auto ok = [&](int k) { return t - 1.0 <= kFollowerTimeout_s && (k == 0 || k == 2); };
        CAPTURE(t, a, b);
        std::size_t missing = 99;
        const bool ready = formup_ready(s, 2, t, &missing);
        CHECK(ready == (ok(a) && ok(b)));
        if (!ready) CHECK(missing == (ok(a) ? 1U : 0U));
      }
  // A listed daemon beyond the samples received is not ready; none listed: ready.
  const FollowerSample one[1] = {waiting};
  std::size_t missing = 99;
  CHECK_FALSE(formup_ready(one, 2, 1.5, &missing));
  CHECK(missing == 1);
  CHECK(formup_ready({}, 0, 1.5, nullptr));
}
