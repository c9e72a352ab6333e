// The form-up across daemons through the real ControlStep (core/cross_switch.hpp): daemon A flies
// the leader uav1 and the follower uav2 and lists follower daemon lab-b; daemon B (lab-b) flies
// uav3 and uav4 as followers of A's leader. uav3 takes off where its straight way to its slot
// crosses uav2's: the two daemons' own form-ups (as before) would cross. A plans ONE form-up over
// all three, shares B's paths, B acks, both fly from the go's start. Without B's ack nobody flies
// the shared plan and B holds; A's uav2 forms up alone when its path clears B's drones, and
// holds too when it does not.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "cross_lab.hpp"
#include "skein/core/leader_way.hpp"

using namespace skein::test::cross;
using skein::daemon::FormationSwitch;
using skein::test::FakeLab;
using Phase = skein::daemon::FormationSwitch::Phase;

namespace {

// The events of `kind` of a daemon's last tick.
std::vector<std::string> events(FakeLab& d, const char* kind) {
  std::vector<std::string> got;
  for (std::size_t k = 0; k < d.out().n_logs; ++k) {
    const auto& r = d.out().logs[k];
    if (r.type == skein::daemon::LogRecord::Type::event && std::string(r.event.kind) == kind)
      got.emplace_back(r.event.text);
  }
  return got;
}

// The leader on the ground under its hover point (0, 0, 1), yaw 0: it climbs straight up, the
// leader frame is the world's (x, y). uav3 at (-0.9, 0.65): its way to its slot (-0.87, -0.5)
// crosses uav2's, from (-1, 0) to (-0.87, 0.5), 0.4 of the way along.
void crossing(Lab& lab) {
  lab.a.drone(0).p = Vec3(0, 0, 0);
  lab.b.drone(0).p = Vec3(-0.9, 0.65, 0);
}

}  // namespace

TEST_CASE("cross formup: B's drones fly A's one form-up over both daemons, clear of uav2") {
  Lab lab;
  crossing(lab);
  const double min_sep = lab.a.step().config().safety.min_separation_m;
  lab.run(0.3);
  REQUIRE(lab.a.request(OpKind::start, "tri", "hover").accepted);
  skein::core::SharedSwitch sw;  // A's form-up as B received it with the go
  double b_start = 0;
  bool b_waited = false, b_acked = false, together = false;
  std::vector<std::string> a_ev, b_ev;
  double min_sp = std::numeric_limits<double>::infinity(), min_real = min_sp, off_path = 0;
  for (int k = 0; k < static_cast<int>(20.0 / FakeLab::kDt); ++k) {
    lab.tick();
    for (auto& e : events(lab.a, "formup")) a_ev.push_back(e);
    for (auto& e : events(lab.b, "formup")) b_ev.push_back(e);
    b_waited = b_waited || lab.state.formup_wait;
    b_acked = b_acked || (lab.state.switch_ack != 0 && !lab.share.sw.go);
    if (sw.id == 0 && lab.share.sw.go && lab.share.sw.formup) {
      sw = lab.share.sw;
      b_start = skein::core::shared_start_time(lab.share);
    }
    const bool a_fly = lab.a.step().switch_phase() == Phase::formup_flying;
    const bool b_fly = lab.b.step().switch_phase() == Phase::formup_flying;
    together = together || (a_fly && b_fly);
    const auto st = lab.a.step().supervisor().state();
    if (st == FleetState::forming || st == FleetState::flying) {
      min_sp = std::min(min_sp, min_pair(lab.setpoints()));
      min_real = std::min(min_real, min_pair(lab.positions()));
    }
    if (b_fly && sw.id != 0) {
      // B's set-points are on A's shared paths (a little ahead: the law's prediction horizon).
      for (std::size_t i = 0; i < 2; ++i) {
        const std::string name = i == 0 ? "uav3" : "uav4";
        std::size_t p = sw.n;
        for (std::size_t q = 0; q < sw.n; ++q)
          if (name == sw.name[q]) p = q;
        REQUIRE(p < sw.n);
        const auto& v = lab.b.out().views[i];
        const Vec3 sp(v.setpoint[0], v.setpoint[1], v.setpoint[2]);
        double best = std::numeric_limits<double>::infinity();
        for (double h = 0; h <= 0.3; h += 0.005)
          best = std::min(
              best,
              (sp - lab.world(skein::core::sample(sw.path[p], lab.b.t() - b_start + h))).norm());
        off_path = std::max(off_path, best);
      }
    }
  }
  CAPTURE(a_ev, b_ev, min_sp, min_real, off_path);
  CHECK(b_waited);  // B held its drones and said so
  CHECK(b_acked);   // ... acked the shared form-up before the go
  REQUIRE(sw.id != 0);
  CHECK(sw.n == 2);
  CHECK(together);  // both daemons flew the form-up at once
  CHECK(off_path < 0.03);
  CHECK(min_sp >= min_sep - 0.02);
  CHECK(min_real >= 0.8 * min_sep);
  CHECK(std::find_if(a_ev.begin(), a_ev.end(), [](const std::string& e) {
          return e.find("across 2 daemons") != std::string::npos;
        }) != a_ev.end());
  CHECK(std::find_if(b_ev.begin(), b_ev.end(), [](const std::string& e) {
          return e.find("flown with the leader's daemon") != std::string::npos;
        }) != b_ev.end());
  CHECK(std::string(lab.a.out().fleet.alert).empty());
  CHECK(std::string(lab.b.out().fleet.alert).empty());
  REQUIRE(lab.a.step().supervisor().state() == FleetState::flying);
  REQUIRE(lab.b.step().supervisor().state() == FleetState::flying);
  CHECK(lab.a.step().switch_phase() == Phase::idle);
  CHECK(lab.b.step().switch_phase() == Phase::idle);
  CHECK(lab.a.out().shared_switch.id == 0);  // withdrawn after it was flown
  // Each at its slot.
  const auto p = lab.positions();
  const auto s = lab.slots();
  for (std::size_t i = 0; i < 3; ++i) {
    CAPTURE(i);
    CHECK((p[i] - lab.world(s[i])).norm() < 0.1);
  }
  // A switch after it works as before.
  const OpReply r = lab.request(OpKind::formation, "wide");
  CAPTURE(r.reason);
  CHECK(r.accepted);
}

TEST_CASE("cross formup: no ack from B - B holds where it took off, uav2 forms up alone") {
  Lab lab;
  lab.a.drone(0).p = Vec3(0, 0, 0);  // under its hover point; B's drones where Lab puts them
  lab.acking = false;                // B's ack never reaches A
  const double min_sep = lab.a.step().config().safety.min_separation_m;
  lab.run(0.3);
  const std::array<Vec3, 2> ground = {lab.b.drone(0).p, lab.b.drone(1).p};
  REQUIRE(lab.a.request(OpKind::start, "tri", "hover").accepted);
  std::vector<std::string> a_ev, b_ev;
  double min_real = std::numeric_limits<double>::infinity();
  bool b_flew = false;
  for (int k = 0; k < static_cast<int>(20.0 / FakeLab::kDt); ++k) {
    lab.tick();
    for (auto& e : events(lab.a, "formup")) a_ev.push_back(e);
    for (auto& e : events(lab.b, "formup")) b_ev.push_back(e);
    b_flew = b_flew || lab.b.step().switch_phase() == Phase::formup_flying;
    CHECK_FALSE(lab.share.sw.go);  // the shared form-up is never started
    min_real = std::min(min_real, min_pair(lab.positions()));
  }
  CAPTURE(a_ev, b_ev, min_real);
  CHECK_FALSE(b_flew);
  CHECK(min_real >= 0.8 * min_sep);
  // A: no ack -> its own plan, checked clear of B's drones, flown.
  CHECK(std::find_if(a_ev.begin(), a_ev.end(), [](const std::string& e) {
          return e.find("follower daemon lab-b did not acknowledge form-up 1 within 2.0 s") == 0;
        }) != a_ev.end());
  CHECK(std::find_if(a_ev.begin(), a_ev.end(), [](const std::string& e) {
          return e.find("its own followers form up alone") == 0;
        }) != a_ev.end());
  const Vec3 uav2 = lab.a.drone(1).p;
  CHECK((uav2 - lab.world(lab.slots()[0])).norm() < 0.1);
  // B: the share withdrawn -> dropped, its drones hold where they took off (leader hovering),
  // the alert says so; it stays held (no switch plans from there).
  const std::string alert = lab.b.out().fleet.alert;
  CAPTURE(alert);
  CHECK(alert.find("form-up 1 dropped: withdrawn by the leader's daemon: holding") == 0);
  CHECK(lab.b.step().switch_phase() == Phase::formup_held);
  CHECK_FALSE(lab.b.out().follower.formup_wait);  // dropped: no longer waiting for one
  for (std::size_t i = 0; i < 2; ++i) {
    CAPTURE(i);
    const Vec3 p = lab.b.drone(i).p;
    CHECK(std::hypot(p.x() - ground[i].x(), p.y() - ground[i].y()) < 0.1);
    CHECK(p.z() > 0.5);
  }
  CHECK(lab.b.step().supervisor().state() == FleetState::flying);
  // A's switch then: refused at once, naming B, which holds (issue 15: not a timeout on its ack).
  const OpReply r = lab.request(OpKind::formation, "wide", 0.2);
  CAPTURE(r.reason);
  CHECK(r.id != 0);
  CHECK_FALSE(r.accepted);
  CHECK(std::string(r.reason).find("follower daemon lab-b holds its drones where they are") == 0);
}

TEST_CASE("cross formup: A's own path not clear of B's drones - A's follower holds too") {
  Lab lab;
  crossing(lab);
  // uav4 on the ground next to uav2's slot ((-0.8, 0.52); 0.56 m from uav2's start): no ack,
  // A's own plan would bring uav2 to 0.07 m of it.
  lab.b.drone(1).p = Vec3(-0.8, 0.52, 0);
  lab.b.drone(0).p = Vec3(-2.5, 0.6, 0);
  lab.acking = false;
  lab.run(0.3);
  const Vec3 ground2 = lab.a.drone(1).p;
  REQUIRE(lab.a.request(OpKind::start, "tri", "hover").accepted);
  lab.run(15.0);
  const std::string alert = lab.a.out().fleet.alert;
  CAPTURE(alert);
  CHECK(alert.find("form-up conflict: uav2 passes") == 0);
  CHECK(alert.find("from lab-b's uav4") != std::string::npos);
  CHECK(lab.a.step().switch_phase() == Phase::formup_held);
  const Vec3 p = lab.a.drone(1).p;
  CHECK(std::hypot(p.x() - ground2.x(), p.y() - ground2.y()) < 0.1);
  const OpReply r = lab.request(OpKind::formation, "wide");
  CHECK_FALSE(r.accepted);
  CHECK(std::string(r.reason).find("the form-up is held (form-up conflict") == 0);
}

TEST_CASE("cross formup: B not told (A plans alone, no mark) forms up on its own plan") {
  Lab lab;
  lab.marking = false;
  // uav3 stands where its straight way to its slot clears A's uav2 (from (-1.5, 1.5) it would
  // pass 0.18 m from it: B's check of its own form-up holds then; see the late-join cases).
  lab.b.drone(0).p = Vec3(-0.9, -3.0, 0);
  lab.run(0.3);
  REQUIRE(lab.a.request(OpKind::start, "tri", "hover").accepted);
  // A's share without the mark: B (as with a leader daemon that does not plan jointly) plans
  // its own form-up as before.
  bool b_held = false;
  for (int k = 0; k < static_cast<int>(15.0 / FakeLab::kDt); ++k) {
    lab.tick();
    b_held = b_held || lab.b.step().switch_phase() == Phase::formup_held;
  }
  CAPTURE(std::string(lab.b.out().fleet.alert));
  CHECK_FALSE(b_held);
  const auto p = lab.positions();
  const auto s = lab.slots();
  for (std::size_t i = 1; i < 3; ++i) CHECK((p[i] - lab.world(s[i])).norm() < 0.1);
}

// A's fleet ticked (up to 40 s) until the joint form-up across 2 daemons is flown: whether it was
// (its event, then the switch idle), the leader's greatest x, y distance from `takeoff` from
// A's `forming` on, and the ticks since then that A was not `forming`.
struct JointWait {
  bool across = false, flown = false;
  double worst = 0;
  int not_forming = 0;
};
JointWait until_joint_flown(Lab& lab, const Vec3& takeoff) {
  JointWait w;
  bool formed = false;
  for (int k = 0; k < static_cast<int>(40.0 / FakeLab::kDt) && !w.flown; ++k) {
    lab.tick();
    for (const auto& e : events(lab.a, "formup"))
      w.across = w.across || e.find("across 2 daemons") != std::string::npos;
    const FleetState st = lab.a.step().supervisor().state();
    formed = formed || st == FleetState::forming;
    if (!formed) continue;
    const Vec3 L = lab.a.drone(0).p;
    w.worst = std::max(w.worst, std::hypot(L.x() - takeoff.x(), L.y() - takeoff.y()));
    if (st != FleetState::forming) ++w.not_forming;
    w.flown = w.across && lab.a.step().switch_phase() == Phase::idle;
  }
  return w;
}

// Issue 15's two-daemon flight: A's leader took off 1.5 m from its trajectory's start and flew
// there at A's `forming` while A's held followers moved with it (leader frame) and B's drones
// still climbed where they stood: the joint plan started too tight (no conflict-free schedule)
// and everyone held. Now A's leader waits where it took off, the fleet `forming`, until the
// joint form-up is flown; then it flies to its start and the trajectory begins.
TEST_CASE("cross formup: A's leader waits where it took off until the joint form-up is flown") {
  Lab lab;
  lab.a.drone(0).p = Vec3(0, 1.5, 0);  // 1.5 m from the hover point (0, 0, 1), as in the sim lab
  lab.run(0.3);
  REQUIRE(lab.a.request(OpKind::start, "tri", "hover").accepted);
  const JointWait w = until_joint_flown(lab, Vec3(0, 1.5, 0));
  CHECK(w.not_forming == 0);  // the trajectory clock stays 0 meanwhile
  REQUIRE(w.across);
  REQUIRE(w.flown);
  CHECK(w.worst < 0.1);
  // Flown: the leader goes on to its start (forming once more), then flies; the followers in
  // their slots around it.
  lab.run(12.0);
  const Vec3 L = lab.a.drone(0).p;
  CHECK(std::hypot(L.x(), L.y()) < 0.1);
  CHECK(lab.a.step().supervisor().state() == FleetState::flying);
  const auto p = lab.positions();
  const auto s = lab.slots();
  for (std::size_t i = 0; i < 3; ++i) {
    CAPTURE(i);
    CHECK((p[i] - lab.world(s[i])).norm() < 0.1);
  }
}

// A late join (B started while A flies: it never saw the form-up mark, and plans its own
// form-up): B checks its drones' straight ways to their slots, from where they are when its
// fleet reaches `forming` (leader frame), against A's followers in A's share (core::check_join).
// uav3 stands where its way crosses A's uav2's slot: B holds its drones (alert naming both).
// A flies; then B joins in flight (it heard nothing of A until then) up to its `forming`.
void late_join(Lab& lab) {
  lab.sharing = false;  // B hears nothing of A until A flies
  lab.run(0.3);
  REQUIRE(lab.a.request(OpKind::start, "tri", "hover").accepted);
  lab.run(50.0);  // A waits for B (kFormupReadyMax_s: B's state is fresh), forms up alone, flies
  REQUIRE(lab.a.step().supervisor().state() == FleetState::flying);
  REQUIRE(lab.b.step().supervisor().state() == FleetState::idle);
  lab.sharing = true;  // B joins in flight
  bool forming = false;
  for (int k = 0; k < static_cast<int>(30.0 / FakeLab::kDt) && !forming; ++k) {
    lab.tick();
    forming = lab.b.step().supervisor().state() == FleetState::forming;
  }
  REQUIRE(forming);
  lab.tick();
}

TEST_CASE("cross formup: a late join whose way crosses A's uav2 holds, naming it") {
  Lab lab;
  lab.b.drone(0).p = Vec3(-0.9, 1.6, 0);  // its way to (-0.87, -0.5) crosses uav2's slot
  late_join(lab);
  const std::string alert = lab.b.out().fleet.alert;
  CAPTURE(alert);
  CHECK(alert.find("form-up not flown: uav3 would pass 0.") == 0);
  CHECK(alert.find("from lab-a's uav2 (") != std::string::npos);
  CHECK(lab.b.step().switch_phase() == Phase::formup_held);
  const Vec3 before = lab.b.drone(0).p;
  lab.run(6.0);  // held where it is (leader frame; the leader hovers): not on its way
  CHECK((lab.b.drone(0).p - before).norm() < 0.3);  // its way to its slot is 2.1 m
  CHECK((lab.b.drone(0).p - lab.world(lab.slots()[1])).norm() > 1.5);
  CHECK(std::string(lab.b.out().fleet.alert) == alert);
  // Issue 15: B takes no switch while its drones hold there (a switch dropped after its ack
  // would fly them straight to their slots): A's switch is refused at once, naming B (it timed
  // out on B's ack, kAckTimeout_s).
  const double asked = lab.a.t();
  const OpReply r = lab.request(OpKind::formation, "wide");
  CAPTURE(r.reason);
  CHECK_FALSE(r.accepted);
  CHECK(std::string(r.reason) ==
        "follower daemon lab-b holds its drones where they are (its form-up was not flown): no "
        "switch: nobody moved");
  CHECK(lab.a.t() - asked < 0.2);
  CHECK(lab.b.step().switch_phase() == Phase::formup_held);
}

// Issue 15: the share carries the leader daemon's first kMaxDaemonDrones drones. When A says it
// flies more, a late join cannot check its ways against the rest: it holds, saying why (its way
// here is clear of the drones the share does carry: it flew before).
TEST_CASE("cross formup: a late join holds when A flies more drones than its share carries") {
  Lab lab;
  lab.claimed_total = 40;                  // A's share says it flies 40 drones
  lab.b.drone(0).p = Vec3(-0.9, -3.0, 0);  // its way clears A's uav2
  late_join(lab);
  const std::string alert = lab.b.out().fleet.alert;
  CAPTURE(alert);
  CHECK(alert ==
        "form-up not flown: lab-a flies 40 drones, its share carries 2: the ways cannot be "
        "checked: holding");
  CHECK(lab.b.step().switch_phase() == Phase::formup_held);
  Lab ok;  // the same join, A's true count: B forms up
  ok.b.drone(0).p = Vec3(-0.9, -3.0, 0);
  late_join(ok);
  CHECK(std::string(ok.b.out().fleet.alert).empty());
  CHECK(ok.b.step().switch_phase() != Phase::formup_held);
}

// A B drone's takeoff reply 12 s late (seen 20 s under load in the two-daemon flight): A waits
// for B past kFormupReady_s (B's state is fresh and B flies no form-up of its own), its leader
// and follower holding where they took off, and flies ONE form-up with B once B waits.
TEST_CASE("cross formup: A waits for a follower daemon whose drone is slow to take off") {
  Lab lab;
  crossing(lab);
  lab.run(0.3);
  REQUIRE(lab.a.request(OpKind::start, "tri", "hover").accepted);
  bool delayed = false, across = false, alone = false;
  for (int k = 0; k < static_cast<int>(40.0 / FakeLab::kDt) && !across; ++k) {
    lab.tick();
    auto& d = lab.b.drone(1);
    if (!delayed && d.flight == skein::core::FlightStatus::taking_off) {
      d.busy_until += 12.0;
      delayed = true;
    }
    for (const auto& e : events(lab.a, "formup")) {
      across = across || e.find("across 2 daemons") != std::string::npos;
      alone = alone || e.find("its own followers") != std::string::npos;
    }
  }
  REQUIRE(delayed);
  CHECK(across);
  CHECK_FALSE(alone);
}

// Issue 15: an external-reference leader (`skeinctl trajectory external`) waits at its takeoff
// point during the joint form-up like the built-in trajectories (it flew to the reference at
// once, A's and B's followers holding in its moving frame); then it flies the reference, and the
// reference's silence still holds, then lands both fleets.
TEST_CASE("cross formup: an external-reference leader waits at its takeoff point too") {
  Lab lab;
  lab.a.drone(0).p = Vec3(0, 0, 0);
  lab.a.reference.x = 1.5;  // 1.5 m from its takeoff point
  lab.a.reference.z = 1.0;
  lab.a.fresh_reference = true;
  const auto& safety = lab.a.step().config().safety;
  const double timeout = lab.a.step().config().dds.reference_timeout_s;
  const double grace = safety.leader_land_timeout_s - safety.leader_hold_timeout_s;
  lab.run(0.3);
  REQUIRE(lab.a.request(OpKind::start, "tri", "external").accepted);
  const JointWait w = until_joint_flown(lab, Vec3(0, 0, 0));
  REQUIRE(w.across);
  REQUIRE(w.flown);
  CHECK(w.worst < 0.1);
  lab.run(20.0);  // then it flies to the reference, the followers in their slots around it
  REQUIRE(lab.a.step().supervisor().state() == FleetState::flying);
  CHECK(lab.a.drone(0).p.x() == Approx(1.5).margin(0.1));
  const auto p = lab.positions();
  const auto s = lab.slots();
  for (std::size_t i = 0; i < 3; ++i) {
    CAPTURE(i);  // near (the fake leader settles a little past the reference: 0.11 m seen)
    CHECK((p[i] - lab.world(s[i])).norm() < 0.2);
  }
  // The reference goes silent: A holds after reference_timeout_s, then lands; B follows.
  lab.a.fresh_reference = false;
  lab.run(timeout - 0.1);
  CHECK(lab.a.step().supervisor().state() == FleetState::flying);
  lab.run(0.2);
  CHECK(lab.a.step().supervisor().state() == FleetState::holding);
  lab.run(grace);
  CHECK(lab.a.step().supervisor().state() == FleetState::landing);
  lab.run(1.0);
  const FleetState b = lab.b.step().supervisor().state();
  CHECK((b == FleetState::landing || b == FleetState::landed));
}

namespace {

// The leader at (0, 1.5) takes off 1.5 m from its hover point (0, 0, 1); B's uav3 stands
// 0.2 m beside that way, at (0.2, 0.8).
void beside_the_way(Lab& lab) {
  lab.a.drone(0).p = Vec3(0, 1.5, 0);
  lab.b.drone(0).p = Vec3(0.2, 0.8, 0);
}

// The alert that the leader holds for `drone`.
bool way_alert(FakeLab& d, const char* drone) {
  const std::string a = d.out().fleet.alert;
  return a.find("leader uav1 holds: its way to its start passes 0.") == 0 &&
         a.find(std::string("from lab-b's ") + drone + " (heard ") != std::string::npos;
}

}  // namespace

// Issue 15: B's uav3 still taking off past kFormupReadyMax_s (B heard A's start 10 s late, and
// uav3's takeoff reply came 22 s late: A gives up the joint form-up): A's leader flew to its start
// at once (uav2 holds: its own way is not clear either), past uav3 climbing 0.2 m beside its
// way. Now it holds where it took off, alert naming uav3, until uav3 is up and B holds it in the
// leader's frame (its state waits for the form-up: it flies with the leader); then it goes on.
TEST_CASE("cross formup: the leader holds while its way passes a B drone still taking off") {
  Lab lab;
  beside_the_way(lab);
  lab.run(0.3);
  lab.sharing = false;  // B hears A's start late
  REQUIRE(lab.a.request(OpKind::start, "tri", "hover").accepted);
  const double t0 = lab.a.t();
  bool delayed = false, alone = false, alerted = false, b_waits = false;
  double worst = 0;  // the leader's x, y distance from its takeoff point while uav3 climbs
  for (int k = 0; k < static_cast<int>(60.0 / FakeLab::kDt); ++k) {
    lab.tick();
    if (lab.a.t() > t0 + 10.0) lab.sharing = true;
    auto& d = lab.b.drone(0);
    if (!delayed && d.flight == skein::core::FlightStatus::taking_off) {
      d.busy_until += 22.0;  // its takeoff reply 22 s late: past A's kFormupReadyMax_s
      delayed = true;
    }
    for (const auto& e : events(lab.a, "formup"))
      alone = alone || e.find("follower daemon lab-b did not wait for the form-up in 30") == 0;
    alerted = alerted || way_alert(lab.a, "uav3");
    b_waits = b_waits || lab.state.formup_wait;
    if (!b_waits) {
      const Vec3 L = lab.a.drone(0).p;
      worst = std::max(worst, std::hypot(L.x(), L.y() - 1.5));
    }
  }
  CAPTURE(std::string(lab.a.out().fleet.alert), std::string(lab.b.out().fleet.alert));
  REQUIRE(delayed);
  CHECK(alone);
  CHECK(alerted);
  CHECK(b_waits);
  CHECK(worst < 0.1);
  const Vec3 L = lab.a.drone(0).p;  // it went on once uav3 waited
  CHECK(std::hypot(L.x(), L.y()) < 0.1);
  CHECK_FALSE(way_alert(lab.a, "uav3"));
  CHECK(lab.b.step().supervisor().state() == FleetState::flying);
}

// Issue 15: B silent from its takeoff on (its state stops reaching A): A's followers hold, and
// its leader flew to its start at once, past where uav3 was last heard climbing. Now it holds
// (alert naming uav3) until B has been silent kSilentDown_s (its drones land on their own rules
// by then), then goes on.
TEST_CASE("cross formup: B silent - the leader holds kSilentDown_s, then goes on") {
  Lab lab;
  beside_the_way(lab);
  lab.run(0.3);
  REQUIRE(lab.a.request(OpKind::start, "tri", "hover").accepted);
  double silent_at = -1, went = -1;
  bool alerted = false;
  for (int k = 0; k < static_cast<int>(60.0 / FakeLab::kDt) && went < 0; ++k) {
    lab.tick();
    if (silent_at < 0 && lab.state.drone[0].active) {
      lab.reporting = false;  // B's state stops here
      silent_at = lab.a.t();
    }
    alerted = alerted || way_alert(lab.a, "uav3");
    const Vec3 L = lab.a.drone(0).p;
    if (std::hypot(L.x(), L.y() - 1.5) > 0.1) went = lab.a.t();
  }
  REQUIRE(silent_at > 0);
  CHECK(alerted);
  REQUIRE(went > 0);
  CHECK(went - silent_at > skein::core::kSilentDown_s);
  CHECK(went - silent_at < skein::core::kSilentDown_s + 1.0);
}
