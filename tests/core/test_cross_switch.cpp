// Formation switches across daemons, the pure rules (core/cross_switch.hpp): follower states'
// freshness and checks, the ack bookkeeping and its refusal, the remote drones in A's plan
// request, A's plan into the share, B's check of a received switch and its PlanResult.
#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "skein/core/cross_switch.hpp"
#include "skein/core/remote_leader.hpp"

using namespace skein::core;

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

FollowerSample follower(const char* id, double rx_s, double age_s, std::uint32_t ack = 0) {
  FollowerSample s;
  std::snprintf(s.daemon_id, sizeof s.daemon_id, "%s", id);
  s.receive_ns = static_cast<std::int64_t>(rx_s * 1e9);
  s.age_at_send_ns = static_cast<std::int64_t>(age_s * 1e9);
  s.switch_ack = ack;
  s.n = 2;
  for (std::size_t i = 0; i < 2; ++i) {
    std::snprintf(s.drone[i].name, sizeof s.drone[i].name, "%s-uav%zu", id, i + 1);
    s.drone[i].lx = -1.0 - static_cast<double>(i);
    s.drone[i].ly = 1.0;
    s.drone[i].slot.lx = -1.0 - static_cast<double>(i);
    s.drone[i].slot.ly = 1.0;
    s.drone[i].active = true;
  }
  return s;
}

SharedSwitch two_paths() {
  SharedSwitch sw;
  sw.id = 7;
  std::strcpy(sw.formation, "wide");
  sw.n = 2;
  std::strcpy(sw.name[0], "uav3");
  std::strcpy(sw.name[1], "uav4");
  sw.path[0].start = Slot{-1, 1, 0, 0};
  sw.path[0].end = Slot{0, 2, 0, 0};
  sw.path[0].duration = 3.0;
  sw.path[1].start = Slot{-2, 1, 0, 0};
  sw.path[1].end = Slot{0, -2, 0, 0};
  sw.path[1].delay = 0.5;
  sw.path[1].duration = 3.0;
  sw.path[1].bump = 0.5;
  sw.total_duration_s = 3.5;
  return sw;
}
}  // namespace

TEST_CASE("cross switch: a follower state is fresh within the timeout of its capture time") {
  for (const double age : {0.0, 0.01, 0.5, 1.9, 2.1, 5.0})
    for (const double wait : {0.0, 0.5, 1.99, 2.5}) {
      CAPTURE(age, wait);
      const FollowerSample s = follower("lab-b", 100.0, age);
      CHECK(follower_sample_time(s) == Approx(100.0 - age));
      CHECK(follower_fresh(s, 100.0 + wait, kFollowerTimeout_s) == (age + wait <= 2.0));
    }
  FollowerSample none;
  CHECK_FALSE(follower_fresh(none, 0.0, 2.0));
}

TEST_CASE("cross switch: check_followers names the silent, stale, foreign or unknown daemon") {
  const std::vector<std::string> ids = {"lab-b", "lab-c"};
  std::array<FollowerSample, 2> s = {follower("lab-b", 10.0, 0.01), follower("lab-c", 10.0, 0.0)};
  char why[160] = {};
  CHECK(check_followers(s, ids, 10.5, 2.0, why, sizeof why));
  REQUIRE_FALSE(check_followers(std::span(s.data(), 1), ids, 10.5, 2.0, why, sizeof why));
  CHECK(std::string(why) == "follower daemon lab-c is silent (no state received)");
  auto silent = s;
  silent[1] = FollowerSample{};
  REQUIRE_FALSE(check_followers(silent, ids, 10.5, 2.0, why, sizeof why));
  CHECK(std::string(why) == "follower daemon lab-c is silent (no state received)");
  REQUIRE_FALSE(check_followers(s, ids, 12.5, 2.0, why, sizeof why));
  CHECK(std::string(why).find("follower daemon lab-b is silent (no state for 2.5") == 0);
  auto foreign = s;
  std::strcpy(foreign[0].daemon_id, "lab-x");
  REQUIRE_FALSE(check_followers(foreign, ids, 10.5, 2.0, why, sizeof why));
  CHECK(std::string(why).find("lab-b: its state comes from 'lab-x'") != std::string::npos);
  for (int field = 0; field < 4; ++field) {
    CAPTURE(field);
    auto bad = s;
    FollowerDrone& d = bad[1].drone[1];
    if (field == 0) d.lx = kNaN;
    if (field == 1) d.dz = kNaN;
    if (field == 2) d.slot.ly = kNaN;
    if (field == 3) d.slot.dyaw = kNaN;
    REQUIRE_FALSE(check_followers(bad, ids, 10.5, 2.0, why, sizeof why));
    CHECK(std::string(why).find("lab-c: the state of lab-c-uav2 is unknown") != std::string::npos);
  }
  auto many = s;
  many[0].n = kMaxDaemonDrones + 1;
  CHECK_FALSE(check_followers(many, ids, 10.5, 2.0, why, sizeof why));
  auto nameless = s;
  nameless[0].drone[0].name[0] = '\0';
  CHECK_FALSE(check_followers(nameless, ids, 10.5, 2.0, why, sizeof why));
}

// The missed ack of issue 15's flight test: B's own form-up still flew (a B drone slow to take
// off: B formed up 16 s after A), B holds no switch then, and A waited kAckTimeout_s for an ack
// that could not come ("did not acknowledge"). B's state says how long its form-up flies; A
// refuses at once, naming it.
TEST_CASE("cross switch: check_followers refuses while a follower daemon forms up, over a sweep") {
  const std::vector<std::string> ids = {"lab-b", "lab-c"};
  for (std::size_t busy = 0; busy < 3; ++busy)  // 2: none forms up
    for (const double left : {1e-6, 0.04, 0.5, 3.21, 12.33, kMaxFormupLeft_s}) {
      CAPTURE(busy, left);
      std::array<FollowerSample, 2> s = {follower("lab-b", 10.0, 0.01),
                                         follower("lab-c", 10.0, 0.0)};
      if (busy < 2) s[busy].formup_left_s = left;
      char why[160] = {};
      if (busy == 2) {
        CHECK(check_followers(s, ids, 10.5, 2.0, why, sizeof why));
        continue;
      }
      // The fallback form-up's check (forming_ok) lets a daemon flying its own form-up pass.
      CHECK(check_followers(s, ids, 10.5, 2.0, why, sizeof why, true));
      REQUIRE_FALSE(check_followers(s, ids, 10.5, 2.0, why, sizeof why));
      char want[160];
      std::snprintf(want, sizeof want,
                    "follower daemon %s is still forming up (%.1f s left): nobody moved",
                    ids[busy].c_str(), std::ceil(left * 10.0) / 10.0);
      CHECK(std::string(why) == want);
      CHECK(std::string(why).find("(0.0 s left)") == std::string::npos);  // rounded up
    }
  for (const double bad :
       {-0.01, kNaN, kMaxFormupLeft_s + 1.0, std::numeric_limits<double>::infinity()}) {
    CAPTURE(bad);
    std::array<FollowerSample, 1> s = {follower("lab-b", 10.0, 0.0)};
    s[0].formup_left_s = bad;
    char why[160] = {};
    REQUIRE_FALSE(check_followers(s, std::span(ids.data(), 1), 10.5, 2.0, why, sizeof why));
    CHECK(std::string(why) == "follower daemon lab-b: its form-up time left is not valid");
    CHECK_FALSE(check_followers(s, std::span(ids.data(), 1), 10.5, 2.0, why, sizeof why, true));
  }
}

// Issue 15: after a late join's conflict (or a joint form-up dropped) B's drones hold where
// they are and B holds no switch; A waited kAckTimeout_s for its ack. B's state says it holds;
// A refuses at once, naming it, over every combination of the two daemons holding.
TEST_CASE("cross switch: check_followers refuses while a follower daemon holds its drones") {
  const std::vector<std::string> ids = {"lab-b", "lab-c"};
  for (unsigned held = 0; held < 4; ++held) {
    CAPTURE(held);
    std::array<FollowerSample, 2> s = {follower("lab-b", 10.0, 0.01), follower("lab-c", 10.0, 0.0)};
    s[0].formup_held = (held & 1) != 0;
    s[1].formup_held = (held & 2) != 0;
    char why[160] = {};
    // The fallback form-up's check (forming_ok): held drones are known, they pass.
    CHECK(check_followers(s, ids, 10.5, 2.0, why, sizeof why, true));
    if (held == 0) {
      CHECK(check_followers(s, ids, 10.5, 2.0, why, sizeof why));
      continue;
    }
    REQUIRE_FALSE(check_followers(s, ids, 10.5, 2.0, why, sizeof why));
    const std::string first = (held & 1) != 0 ? "lab-b" : "lab-c";
    CHECK(std::string(why) == "follower daemon " + first +
                                  " holds its drones where they are (its form-up was not "
                                  "flown): no switch: nobody moved");
  }
}

TEST_CASE("cross switch: acks over every combination of daemons acked, fresh and timed out") {
  const std::vector<std::string> ids = {"a0", "a1", "a2"};
  for (unsigned acked = 0; acked < 8; ++acked)
    for (unsigned stale = 0; stale < 8; ++stale)
      for (const double wait : {0.5, 2.5}) {
        CAPTURE(acked, stale, wait);
        const double t = 100.0 + wait;
        std::array<FollowerSample, 3> s;
        for (std::size_t k = 0; k < 3; ++k)
          s[k] = follower(ids[k].c_str(), (stale >> k & 1u) ? t - 3.0 : t, 0.0,
                          (acked >> k & 1u) ? 5u : 4u);
        AckBook b = open_acks(5, s, 100.0);
        std::size_t missing = 99;
        const AckVerdict v = take_acks(b, s, t, kAckTimeout_s, &missing);
        const unsigned good = acked & ~stale & 7u;
        if (good == 7u) {
          CHECK(v == AckVerdict::all);
        } else if (wait < kAckTimeout_s) {
          CHECK(v == AckVerdict::waiting);
        } else {
          CHECK(v == AckVerdict::timed_out);
          std::size_t first = 0;
          while (good >> first & 1u) ++first;
          CHECK(missing == first);
        }
        for (std::size_t k = 0; k < 3; ++k) CHECK(b.acked[k] == ((good >> k & 1u) != 0));
      }
  // An ack taken and then withdrawn (B dropped the switch: its operator held or landed it, the
  // share went stale, its supervisor refused) or gone stale: dropped, naming the daemon.
  for (const bool stale : {false, true}) {
    CAPTURE(stale);
    std::array<FollowerSample, 2> s = {follower("x", 0.1, 0.0, 9), follower("y", 0.1, 0.0, 8)};
    AckBook b = open_acks(9, s, 0.0);
    std::size_t missing = 99;
    CHECK(take_acks(b, s, 0.1, 2.0, &missing) == AckVerdict::waiting);
    s[1].switch_ack = 9;
    if (stale)
      s[0].receive_ns = 0;  // never fresh again (as if its state stopped)
    else
      s[0].switch_ack = 0;
    CHECK(take_acks(b, s, 0.2, 2.0, &missing) == AckVerdict::dropped);
    CHECK(missing == 0);
  }
  std::array<FollowerSample, 1> s = {follower("x", 0.1, 0.0, 9)};
  AckBook b = open_acks(9, s, 0.0);
  CHECK(take_acks(b, s, 0.1, 2.0, nullptr) == AckVerdict::all);
  s[0].switch_ack = 0;
  CHECK(take_acks(b, s, 0.2, 2.0, nullptr) == AckVerdict::dropped);
  AckBook none;
  CHECK(take_acks(none, s, 0.2, 2.0, nullptr) == AckVerdict::none);
  char why[160];
  ack_refusal(why, sizeof why, "lab-b", 3, 2.0);
  CHECK(std::string(why) ==
        "follower daemon lab-b did not acknowledge switch 3 within 2.0 s: "
        "nobody moved");
  ack_refusal(why, sizeof why, "lab-b", 3, 2.0, true);
  CHECK(std::string(why) == "follower daemon lab-b dropped switch 3 after its ack: nobody moved");
  ack_refusal(why, sizeof why, "lab-b", 4, 2.0, false, "form-up");
  CHECK(std::string(why) ==
        "follower daemon lab-b did not acknowledge form-up 4 within 2.0 s: nobody moved");
}

TEST_CASE("cross switch: a follower daemon without an active drone need not ack") {
  // Every combination of daemons with / without an active drone, acking or silent.
  for (unsigned landed = 0; landed < 8; ++landed)
    for (unsigned acked = 0; acked < 8; ++acked) {
      CAPTURE(landed, acked);
      std::array<FollowerSample, 3> s;
      for (std::size_t k = 0; k < 3; ++k) {
        s[k] = follower("d", 102.5, 0.0, (acked >> k & 1u) ? 5u : 0u);
        if (landed >> k & 1u)
          for (auto& d : s[k].drone) d.active = false;
      }
      AckBook b = open_acks(5, s, 100.0);
      for (std::size_t k = 0; k < 3; ++k) CHECK(b.needed[k] == ((landed >> k & 1u) == 0));
      std::size_t missing = 99;
      const AckVerdict v = take_acks(b, s, 102.5, 2.0, &missing);
      const unsigned need = ~landed & 7u;
      if ((acked & need) == need) {
        CHECK(v == AckVerdict::all);
      } else {
        CHECK(v == AckVerdict::timed_out);
        std::size_t first = 0;
        while (((need & ~acked) >> first & 1u) == 0) ++first;
        CHECK(missing == first);
      }
    }
}

TEST_CASE("cross switch: the active remote drones join the plan request, indexed per daemon") {
  std::array<FollowerSample, 2> s = {follower("b", 1, 0), follower("c", 1, 0)};
  s[1].drone[0].active = false;
  PlanRequest q;
  q.n = 1;
  q.drone[0] = 1;
  char why[96];
  REQUIRE(add_remote_followers(q, s, 2, why, sizeof why));
  REQUIRE(q.n == 4);
  CHECK(q.drone[1] == remote_index(2, 0, 0));
  CHECK(q.drone[2] == remote_index(2, 0, 1));
  CHECK(q.drone[3] == remote_index(2, 1, 1));
  CHECK(q.drone[3] == static_cast<int>(2 + kMaxDaemonDrones + 1));
  CHECK(q.current[3][0] == -2.0);
  CHECK(q.start[3].lx == -2.0);
  // Too many remote drones: refused.
  std::array<FollowerSample, 3> big;
  for (auto& f : big) {
    f = follower("x", 1, 0);
    f.n = kMaxDaemonDrones;
    for (std::size_t i = 0; i < f.n; ++i) f.drone[i].active = true;
  }
  PlanRequest q2;
  CHECK_FALSE(add_remote_followers(q2, big, 2, why, sizeof why));
  CHECK(std::string(why).find("more than 32 remote followers") != std::string::npos);
}

TEST_CASE("cross switch: A's plan into the share and back into B's PlanResult") {
  std::array<FollowerSample, 2> s = {follower("b", 1, 0), follower("c", 1, 0)};
  PlanResult p;
  p.feasible = true;
  p.n = 3;
  p.total_duration_s = 4.0;
  p.drone[0] = 1;                      // A's own follower: not shared
  p.drone[1] = remote_index(2, 1, 0);  // c-uav1
  p.drone[2] = remote_index(2, 0, 1);  // b-uav2
  for (std::size_t k = 0; k < 3; ++k) {
    p.path[k].end.lx = static_cast<double>(k);
    p.path[k].duration = 3.0;
    p.path[k].delay = 0.25 * static_cast<double>(k);
  }
  SharedSwitch sw;
  share_plan(p, s, 2, 11, "wide", sw);
  REQUIRE(sw.n == 2);
  CHECK(sw.id == 11);
  CHECK(std::string(sw.formation) == "wide");
  CHECK(std::string(sw.name[0]) == "c-uav1");
  CHECK(std::string(sw.name[1]) == "b-uav2");
  CHECK(sw.path[1].delay == 0.5);
  CHECK_FALSE(sw.go);
  CHECK(sw.total_duration_s == 4.0);
  // B ("b": b-uav1, b-uav2) takes its part: b-uav2 only (b-uav1 inactive here).
  const std::vector<std::string> names = {"b-uav1", "b-uav2"};
  const bool active[] = {false, true};
  char why[160];
  REQUIRE(check_shared_switch(sw, names, active, why, sizeof why));
  PlanResult out;
  plan_from_shared(sw, names, out);
  REQUIRE(out.n == 1);
  CHECK(out.drone[0] == 1);
  CHECK(out.path[0].end.lx == 2.0);
  CHECK(out.op_id == 11);
  CHECK(out.feasible);
  CHECK(out.formation == -1);
  CHECK(out.total_duration_s == 4.0);
  // b-uav1 active too: the switch has no path for it.
  const bool both[] = {true, true};
  REQUIRE_FALSE(check_shared_switch(sw, names, both, why, sizeof why));
  CHECK(std::string(why) == "switch 11 has no path for b-uav1 (active here)");
}

TEST_CASE("cross switch: B refuses a shared switch with any bad value") {
  const std::vector<std::string> names = {"uav3", "uav4"};
  const bool active[] = {true, true};
  char why[160];
  REQUIRE(check_shared_switch(two_paths(), names, active, why, sizeof why));
  // Every numeric field of every path, each made non-finite or out of range.
  for (std::size_t k = 0; k < 2; ++k)
    for (int field = 0; field < 10; ++field) {
      CAPTURE(k, field);
      SharedSwitch sw = two_paths();
      SlotPath& p = sw.path[k];
      switch (field) {
        case 0:
          p.start.lx = kNaN;
          break;
        case 1:
          p.start.dz = kNaN;
          break;
        case 2:
          p.end.ly = kNaN;
          break;
        case 3:
          p.end.dyaw = kNaN;
          break;
        case 4:
          p.delay = -0.1;
          break;
        case 5:
          p.duration = 0.0;
          break;
        case 6:
          p.bump = kNaN;
          break;
        case 7:
          p.bump_ramp = 0.6;
          break;
        case 8:
          p.duration = 10.0;
          break;  // ends after the switch's total duration
        default:
          p.delay = kNaN;
          break;
      }
      REQUIRE_FALSE(check_shared_switch(sw, names, active, why, sizeof why));
      CHECK(std::string(why) == "switch 7: the path of " + names[k] + " is not valid");
    }
  SharedSwitch twice = two_paths();
  std::strcpy(twice.name[1], "uav3");
  REQUIRE_FALSE(check_shared_switch(twice, names, active, why, sizeof why));
  CHECK(std::string(why) == "switch 7 names uav3 twice");
  SharedSwitch zero = two_paths();
  zero.id = 0;
  CHECK_FALSE(check_shared_switch(zero, names, active, why, sizeof why));
  SharedSwitch total = two_paths();
  total.total_duration_s = kNaN;
  CHECK_FALSE(check_shared_switch(total, names, active, why, sizeof why));
  SharedSwitch offset = two_paths();
  offset.start_offset_s = std::numeric_limits<double>::infinity();
  CHECK_FALSE(check_shared_switch(offset, names, active, why, sizeof why));
  for (const double off : {-1.5, -1.0, 0.0, 0.3, 5.0, 5.5, 1e9}) {
    CAPTURE(off);
    SharedSwitch o = two_paths();
    o.start_offset_s = off;
    const bool in = off >= kMinStartOffset_s && off <= kMaxStartOffset_s;
    CHECK(check_shared_switch(o, names, active, why, sizeof why) == in);
    if (!in) CHECK(std::string(why).find("switch 7: start offset") != std::string::npos);
  }
  SharedSwitch many = two_paths();
  many.n = kMaxSharedDrones + 1;
  CHECK_FALSE(check_shared_switch(many, names, active, why, sizeof why));
  SharedSwitch unnamed = two_paths();
  unnamed.name[0][0] = '\0';
  CHECK_FALSE(check_shared_switch(unnamed, names, active, why, sizeof why));
  // Another daemon's drones in the switch are fine: B takes its own.
  SharedSwitch more = two_paths();
  more.n = 3;
  std::strcpy(more.name[2], "uav9");
  more.path[2] = more.path[0];
  CHECK(check_shared_switch(more, names, active, why, sizeof why));
}

TEST_CASE("cross switch: the start on B's clock is the share's capture time plus the offset") {
  for (const double age : {0.0, 0.02, 0.3})
    for (const double offset : {-0.1, 0.0, 0.28}) {
      CAPTURE(age, offset);
      RemoteLeaderSample s;
      s.receive_ns = 50'000'000'000;
      s.age_at_send_ns = static_cast<std::int64_t>(age * 1e9);
      s.sw.start_offset_s = offset;
      CHECK(shared_start_time(s) == Approx(50.0 - age + offset));
    }
}

TEST_CASE("cross switch: form-up check points are the fresh, active drones' positions and slots") {
  std::array<FollowerSample, 2> s = {follower("b", 10.0, 0.0), follower("c", 5.0, 0.0)};
  s[0].drone[0].active = false;
  s[0].drone[1].slot.dz = 0.25;
  PlanRequest q;
  add_fixed_followers(q, s, 10.5);  // c is stale: left out
  REQUIRE(q.n_fixed == 2);
  CHECK(q.fixed[0][0] == -2.0);  // b-uav2 where it is
  CHECK(q.fixed[1][2] == 0.25);  // ... and its slot
  const char* drone = nullptr;
  const char* daemon = nullptr;
  bool position = false;
  REQUIRE(fixed_point_of(s, 10.5, 1, &drone, &daemon, &position));
  CHECK(std::string(drone) == "b-uav2");
  CHECK(std::string(daemon) == "b");
  CHECK_FALSE(position);
  REQUIRE(fixed_point_of(s, 10.5, 0, &drone, &daemon, &position));
  CHECK(position);
  CHECK_FALSE(fixed_point_of(s, 10.5, 2, &drone, &daemon, &position));
  // Both fresh: c's two drones after b's one.
  add_fixed_followers(q, s, 6.0);
  CHECK(q.n_fixed == 6);
  REQUIRE(fixed_point_of(s, 6.0, 4, &drone, &daemon, &position));
  CHECK(std::string(drone) == "c-uav2");
}

TEST_CASE("cross switch: the clearance of planned paths from fixed points, and the conflict") {
  PlanResult p;
  p.n = 1;
  p.drone[0] = 1;
  p.path[0].start = Slot{-1, -1, 0, 0};
  p.path[0].end = Slot{-1, 1, 0, 0};  // crosses (-1, 0) halfway
  p.path[0].duration = 2.0;
  p.total_duration_s = 2.0;
  for (const double off : {0.0, 0.2, 0.45, 0.7, 1.5}) {
    CAPTURE(off);
    const double pts[2][3] = {{5, 5, 0}, {-1 + off, 0, 0}};
    int path = -2, point = -2;
    CHECK(fixed_clearance(p, pts, 2, 0.01, &path, &point) == Approx(off).margin(1e-3));
    CHECK(path == 0);
    CHECK(point == 1);
  }
  int path = -2, point = -2;
  CHECK(std::isinf(fixed_clearance(p, nullptr, 0, 0.01, &path, &point)));
  CHECK(path == -1);
  // plan_switch reports a conflict under the min separation, and none over it.
  PlanRequest q;
  q.n = 1;
  q.m = 1;
  q.drone[0] = 1;
  q.start[0] = Slot{-1, -1, 0, 0};
  q.current[0][0] = -1;
  q.current[0][1] = -1;
  q.target[0] = Slot{-1, 1, 0, 0};
  q.assign = false;
  q.min_separation_m = 0.5;
  q.n_fixed = 1;
  for (const double off : {0.3, 0.8}) {
    CAPTURE(off);
    q.fixed[0][0] = -1 + off;
    q.fixed[0][1] = 0;
    const PlanResult r = plan_switch(q);
    REQUIRE(r.feasible);  // a check, not a refusal
    CHECK(r.fixed_clearance_m == Approx(off).margin(1e-3));
    CHECK(r.conflict_path == (off < 0.5 ? 0 : -1));
    CHECK(r.conflict_point == (off < 0.5 ? 0 : -1));
  }
}
