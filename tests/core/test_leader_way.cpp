// The leader's way after a form-up across daemons not flown jointly (core/leader_way.hpp): the
// least x, y distance of the segment from -> to to each counted follower daemon drone, placed
// from its leader-frame report around `from` (yaw psi_L), against the min separation.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>

#include "skein/core/leader_way.hpp"

using namespace skein::core;

namespace {

constexpr double kMinSep = 0.5;
constexpr double kT = 100.0;  // A's clock at the check, s

// One follower daemon's state heard `age` s before kT, drone 0 at (lx, ly) in the leader frame.
FollowerSample heard(double age, double lx, double ly, bool active = true, bool airborne = false) {
  FollowerSample s;
  std::strcpy(s.daemon_id, "lab-b");
  s.n = 2;
  std::strcpy(s.drone[0].name, "uav3");
  s.drone[0].lx = lx;
  s.drone[0].ly = ly;
  s.drone[0].dz = -0.9;  // still on the ground under a leader at 0.9 m: a column all the same
  s.drone[0].active = active;
  s.drone[0].airborne = airborne;
  std::strcpy(s.drone[1].name, "uav4");
  s.drone[1].lx = -5;  // far away
  s.drone[1].active = true;
  s.receive_ns = static_cast<std::int64_t>((kT - age) * 1e9);
  return s;
}

}  // namespace

TEST_CASE("leader way: the least x-y distance of its way to a drone, swept over offset and yaw") {
  // The way: 2 m along the leader frame's x from where the leader is (world), whatever its yaw.
  for (double yaw : {0.0, 0.7, M_PI / 2, -2.5}) {
    const Vec3 from(1.0, -2.0, 1.0);
    const Vec3 to = from + Vec3(2 * std::cos(yaw), 2 * std::sin(yaw), 0.4);  // z does not count
    for (double along : {-0.3, 0.0, 1.0, 2.0, 2.4}) {
      for (double off = -1.0; off <= 1.0 + 1e-9; off += 0.05) {
        const FollowerSample s[] = {heard(1.0, along, off)};
        const LeaderWay w = check_leader_way(from, to, yaw, s, kT, kMinSep);
        const double dx = along < 0 ? -along : along > 2 ? along - 2 : 0.0;
        const double want = std::hypot(dx, off);
        CAPTURE(yaw, along, off);
        CHECK(w.distance_m == Approx(want).margin(1e-9));
        CHECK(w.clear == (want >= kMinSep));
        if (!w.clear) {
          CHECK(w.named);
          CHECK(w.daemon == 0);
          CHECK(w.drone == 0);
          CHECK(w.age_s == Approx(1.0).margin(1e-6));
        }
      }
    }
  }
}

TEST_CASE(
    "leader way: which drones count - heard and active and not waiting fresh nor silent long") {
  const Vec3 from(0, 1.5, 1), to(0, 0, 1);
  const double lx = 0.2, ly = -0.7;  // 0.2 m beside the way, yaw 0
  struct Case {
    const char* what;
    FollowerSample s;
    bool counts;
  };
  FollowerSample waiting = heard(1.0, lx, ly);
  waiting.formup_wait = true;  // fresh and holding in the leader frame: flies with the leader
  FollowerSample waited = heard(kFollowerTimeout_s + 0.1, lx, ly);
  waited.formup_wait = true;  // ... but silent since: it may hold in the world now
  FollowerSample holding = heard(1.0, lx, ly);
  holding.formup_held = true;  // its form-up dropped, holding in the leader frame: the same
  FollowerSample held = heard(kFollowerTimeout_s + 0.1, lx, ly);
  held.formup_held = true;
  FollowerSample never = heard(1.0, lx, ly);
  never.receive_ns = 0;
  const Case cases[] = {
      {"fresh, taking off", heard(0.5, lx, ly), true},
      {"silent 10 s", heard(10.0, lx, ly), true},
      {"silent just under kSilentDown_s", heard(kSilentDown_s - 0.1, lx, ly), true},
      {"silent past kSilentDown_s: down", heard(kSilentDown_s + 0.1, lx, ly), false},
      {"inactive, on the ground", heard(0.5, lx, ly, false), false},
      {"inactive but airborne (retired, landing)", heard(0.5, lx, ly, false, true), true},
      {"retired and airborne, silent 10 s", heard(10.0, lx, ly, false, true), true},
      {"fresh, waiting for the joint form-up", waiting, false},
      {"waited, then silent", waited, true},
      {"fresh, holding its drones (a form-up dropped)", holding, false},
      {"held, then silent", held, true},
      {"never heard", never, false},
  };
  for (const Case& c : cases) {
    CAPTURE(c.what);
    const FollowerSample s[] = {c.s};
    const LeaderWay w = check_leader_way(from, to, 0.0, s, kT, kMinSep);
    CHECK(w.clear == !c.counts);
    if (c.counts) CHECK(w.distance_m == Approx(0.2).margin(1e-9));
  }
  // Nothing to check: clear, +inf.
  const LeaderWay none = check_leader_way(from, to, 0.0, {}, kT, kMinSep);
  CHECK(none.clear);
  CHECK(std::isinf(none.distance_m));
}

TEST_CASE("leader way: the closest of two daemons is named and a non-finite value is a conflict") {
  const Vec3 from(0, 0, 1), to(2, 0, 1);
  FollowerSample s[] = {heard(1.0, 1.0, 0.45), heard(1.0, 1.0, 0.3)};
  std::strcpy(s[1].daemon_id, "lab-c");
  LeaderWay w = check_leader_way(from, to, 0.0, s, kT, kMinSep);
  CHECK_FALSE(w.clear);
  CHECK(w.daemon == 1);
  CHECK(w.distance_m == Approx(0.3).margin(1e-9));
  s[0].drone[0].lx = std::nan("");
  w = check_leader_way(from, to, 0.0, s, kT, kMinSep);
  CHECK_FALSE(w.clear);
  CHECK(std::isnan(w.distance_m));
  CHECK(w.named);
  CHECK(w.daemon == 0);
  const FollowerSample far[] = {heard(1.0, 1.0, 3.0)};
  w = check_leader_way(from, Vec3(std::nan(""), 0, 1), 0.0, far, kT, kMinSep);
  CHECK_FALSE(w.clear);
}
