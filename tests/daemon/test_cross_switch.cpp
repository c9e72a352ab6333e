// Formation switches across daemons through the real ControlStep (core/cross_switch.hpp): daemon
// A flies the leader uav1 and the follower uav2 and lists follower daemon lab-b; daemon B (lab-b)
// flies uav3 and uav4 as followers of A's leader. A's `formation wide` plans one assignment over
// all three followers, shares it, waits for B's ack, and both fly the paths from the same start.
// The share and B's follower state cross as the bridges would carry them (one tick late).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "cross_lab.hpp"

using namespace skein::test::cross;
using skein::test::FakeLab;

namespace {

bool same(const Slot& x, const Slot& y) {
  return std::abs(x.lx - y.lx) < 1e-9 && std::abs(x.ly - y.ly) < 1e-9 &&
         std::abs(x.dz - y.dz) < 1e-9;
}

}  // namespace

TEST_CASE("cross switch: A switches its and B's followers in one assignment after B acks") {
  Lab lab;
  lab.fly();
  const auto before = lab.slots();
  std::array<double, 3> err_before{};
  for (std::size_t i = 0; i < 3; ++i)
    err_before[i] = (lab.positions()[i] - lab.world(before[i])).norm();
  const double min_sep = lab.a.step().config().safety.min_separation_m;
  const OpReply r = lab.request(OpKind::formation, "wide");
  REQUIRE(r.accepted);
  CHECK(std::string(r.reason).find("switching to wide across 2 daemons") != std::string::npos);
  CHECK(lab.a.step().supervisor().state() == FleetState::switching);
  // B acked (A started only then) and switches with A.
  CHECK(lab.state.switch_ack != 0);
  lab.tick();
  CHECK(lab.b.step().supervisor().state() == FleetState::switching);
  CHECK(lab.b.step().switch_phase() == skein::daemon::FormationSwitch::Phase::switch_flying);
  double min_sp = std::numeric_limits<double>::infinity();
  double min_real = min_sp;
  for (int k = 0; k < 400 && (lab.a.step().supervisor().state() == FleetState::switching ||
                              lab.b.step().supervisor().state() == FleetState::switching);
       ++k) {
    lab.tick();
    min_sp = std::min(min_sp, min_pair(lab.setpoints()));
    min_real = std::min(min_real, min_pair(lab.positions()));
  }
  CAPTURE(min_sp, min_real);
  CHECK(min_sp >= min_sep - 1e-3);  // along the planned paths, A's and B's followers together
  CHECK(min_real >= 0.8 * min_sep);
  REQUIRE(lab.a.step().supervisor().state() == FleetState::flying);
  REQUIRE(lab.b.step().supervisor().state() == FleetState::flying);
  CHECK(std::string(lab.a.out().fleet.formation) == "wide");
  // Every follower has one of wide's slots, no two the same, and the slots moved.
  const auto after = lab.slots();
  std::array<int, 3> taken = {-1, -1, -1};
  for (std::size_t i = 0; i < 3; ++i) {
    for (std::size_t k = 0; k < 3; ++k)
      if (same(after[i], kWide[k])) taken[i] = static_cast<int>(k);
    CAPTURE(i);
    CHECK(taken[i] >= 0);
    CHECK_FALSE(same(after[i], before[i]));
  }
  CHECK(taken[0] != taken[1]);
  CHECK(taken[0] != taken[2]);
  CHECK(taken[1] != taken[2]);
  lab.run(10.0);  // settled: each follower at its new slot
  const auto p = lab.positions();
  for (std::size_t i = 0; i < 3; ++i) {
    CAPTURE(i, err_before[i], (p[i] - lab.world(after[i])).norm());
    // As close to its new slot as it was to its old one (B's followers of the remote leader
    // sit ~0.08 m off their slots in this kinematic lab before any switch), and within 0.05 m
    // where it was.
    CHECK((p[i] - lab.world(after[i])).norm() < std::max(0.05, err_before[i]) + 0.01);
  }
  // The shared switch is withdrawn after it was flown; B does not take it again.
  CHECK(lab.a.out().shared_switch.id == 0);
  CHECK(lab.b.step().switch_phase() == skein::daemon::FormationSwitch::Phase::idle);
}

TEST_CASE("cross switch: B silent -> A refuses naming lab-b and nobody moves") {
  Lab lab;
  lab.fly();
  const auto before = lab.slots();
  lab.reporting = false;  // B's state stops reaching A
  lab.run(2.5);
  const OpReply r = lab.request(OpKind::formation, "wide");
  CHECK_FALSE(r.accepted);
  CHECK(std::string(r.reason).find("follower daemon lab-b is silent") != std::string::npos);
  lab.run(1.0);
  CHECK(lab.a.step().supervisor().state() == FleetState::flying);
  CHECK(lab.b.step().supervisor().state() == FleetState::flying);
  const auto after = lab.slots();
  for (std::size_t i = 0; i < 3; ++i) CHECK(same(after[i], before[i]));
  CHECK(std::string(lab.a.out().fleet.formation) == "tri");
}

TEST_CASE("cross switch: B's ack never arrives -> A refuses after the timeout naming lab-b") {
  Lab lab;
  lab.fly();
  const auto before = lab.slots();
  lab.acking = false;
  const double t0 = lab.a.t();
  const OpReply r = lab.request(OpKind::formation, "wide");
  CHECK_FALSE(r.accepted);
  CHECK(
      std::string(r.reason) ==
      "follower daemon lab-b did not acknowledge switch 2 within 2.0 s: nobody moved");  // 1: the
                                                                                         // form-up
  CHECK(lab.a.t() - t0 == Approx(skein::core::kAckTimeout_s).margin(0.1));
  CHECK(lab.a.out().shared_switch.id == 0);  // withdrawn
  lab.run(0.5);                              // ... so B drops the switch it held
  CHECK(lab.b.step().switch_phase() == skein::daemon::FormationSwitch::Phase::idle);
  CHECK(lab.a.step().supervisor().state() == FleetState::flying);
  CHECK(lab.b.step().supervisor().state() == FleetState::flying);
  const auto after = lab.slots();
  for (std::size_t i = 0; i < 3; ++i) CHECK(same(after[i], before[i]));
  // A new request after that switches (B acks again).
  lab.acking = true;
  CHECK(lab.request(OpKind::formation, "wide").accepted);
}

TEST_CASE("cross switch: B's state carries its loop tick time (the age at send is from it)") {
  Lab lab;
  lab.run(0.3);
  const auto now = [](double t) { return static_cast<std::int64_t>(t * 1e9); };
  CHECK(lab.b.out().follower.tick_ns == now(lab.b.t()));
  lab.tick();
  CHECK(lab.b.out().follower.tick_ns == now(lab.b.t()));
  CHECK(lab.b.out().follower.tick_ns > 0);
}

TEST_CASE("cross switch: B's own formation request is refused naming A's daemon") {
  Lab lab;
  lab.fly();
  const auto r = lab.b.request(OpKind::formation, "tri");
  CHECK_FALSE(r.accepted);
  CHECK(std::string(r.reason).find("the authority for formation switches: send it to daemon "
                                   "lab-a") != std::string::npos);
}

TEST_CASE("cross switch: A's form-up passing a follower daemon's drone is reported") {
  Lab lab;
  lab.run(0.3);
  lab.reporting = false;  // B's state as A gets it: a drone of B right on uav2's way to its slot
  lab.state = lab.b.out().follower;
  const Slot target = lab.a.step().slot(1);
  // uav2 takes off at (-1, 0) next to the leader at (0, -1): its slot's leader-frame midpoint.
  skein::core::FollowerDrone& d = lab.state.drone[0];
  d.active = true;
  d.lx = 0.5 * (target.lx + (-1.0 - 0.0));
  d.ly = 0.5 * (target.ly + (0.0 - -1.0));
  d.dz = 0.0;
  d.slot = Slot{d.lx, d.ly, 0, 0};
  lab.state.receive_ns = static_cast<std::int64_t>(lab.a.t() * 1e9);
  REQUIRE(lab.a.request(OpKind::start, "tri", "hover").accepted);
  // B's state fresh, never waiting: A waits for it (kFormupReadyMax_s), then plans alone.
  for (int k = 0; k < static_cast<int>(45.0 / FakeLab::kDt) && lab.a.out().fleet.alert[0] == '\0';
       ++k) {
    lab.state.receive_ns = static_cast<std::int64_t>((lab.a.t() + FakeLab::kDt) * 1e9);
    lab.tick();
  }
  const std::string alert = lab.a.out().fleet.alert;
  CAPTURE(alert);
  CHECK(alert.find("form-up conflict: uav2 passes") == 0);
  CHECK(alert.find("from lab-b's uav3") != std::string::npos);
}

TEST_CASE("cross switch: A's form-up clear of the follower daemon's drones reports nothing") {
  Lab lab;
  lab.fly();
  CHECK(std::string(lab.a.out().fleet.alert).empty());
}

namespace {

// B's "switch" events of its last tick.
std::vector<std::string> switch_events(FakeLab& b) {
  std::vector<std::string> got;
  for (std::size_t k = 0; k < b.out().n_logs; ++k) {
    const auto& r = b.out().logs[k];
    if (r.type == skein::daemon::LogRecord::Type::event && std::string(r.event.kind) == "switch")
      got.emplace_back(r.event.text);
  }
  return got;
}

// A's share as the bridge carries it, written by hand from now on (A's own share stops).
void hand_share(Lab& lab, const skein::core::SharedSwitch& sw) {
  lab.sharing = false;
  lab.share.sw = sw;
  lab.share.receive_ns = static_cast<std::int64_t>((lab.a.t() + FakeLab::kDt) * 1e9);
  lab.share.age_at_send_ns = static_cast<std::int64_t>(FakeLab::kDt * 1e9);
  ++lab.share.seq;
}

// Ticks until B holds a switch of A's (A's `formation wide` sent, B's ack kept from A).
skein::core::SharedSwitch held_by_b(Lab& lab) {
  lab.acking = false;
  OpRequest r;
  r.id = ++lab.next_id;
  r.kind = OpKind::formation;
  skein::daemon::set_field(r.arg, "wide");
  lab.tick({r});
  for (int k = 0;
       k < 200 && lab.b.step().switch_phase() != skein::daemon::FormationSwitch::Phase::switch_held;
       ++k)
    lab.tick();
  REQUIRE(lab.b.step().switch_phase() == skein::daemon::FormationSwitch::Phase::switch_held);
  return lab.share.sw;
}

}  // namespace

TEST_CASE("cross switch: B drops a go whose start is more than 0.2 s in the past") {
  for (const double late : {0.1, 0.5}) {
    CAPTURE(late);
    Lab lab;
    lab.fly();
    const auto before = lab.slots();
    skein::core::SharedSwitch sw = held_by_b(lab);
    sw.go = true;
    // The start `late` s before the share's capture (+ its 2-tick age on B's clock).
    sw.start_offset_s = -late;
    hand_share(lab, sw);
    lab.tick();
    const auto ev = switch_events(lab.b);
    if (late < skein::core::kMaxGoLate_s) {
      CHECK(lab.b.step().switch_phase() == skein::daemon::FormationSwitch::Phase::switch_flying);
    } else {
      CHECK(lab.b.step().switch_phase() == skein::daemon::FormationSwitch::Phase::idle);
      CHECK(lab.b.step().supervisor().state() == FleetState::flying);
      REQUIRE(ev.size() == 1);
      CHECK(ev[0].find("switch 2 dropped: its go came 0.5") == 0);  // 1 was the form-up
      CHECK(lab.b.out().follower.switch_ack == 0);                  // A sees the ack go
      const auto after = lab.slots();
      CHECK(same(after[1], before[1]));
      CHECK(same(after[2], before[2]));
    }
  }
}

TEST_CASE("cross switch: B drops a go whose start offset is out of bounds") {
  Lab lab;
  lab.fly();
  skein::core::SharedSwitch sw = held_by_b(lab);
  sw.go = true;
  sw.start_offset_s = 9.0;
  hand_share(lab, sw);
  lab.tick();
  CHECK(lab.b.step().switch_phase() == skein::daemon::FormationSwitch::Phase::idle);
  const auto ev = switch_events(lab.b);
  REQUIRE(ev.size() == 1);
  CHECK(ev[0] == "switch 2 dropped: start offset 9.00 s outside [-1.0, 5.0] s");
}

TEST_CASE("cross switch: after A restarts (its share's seq goes back) B takes an id again") {
  Lab lab;
  lab.fly();
  skein::core::SharedSwitch sw = held_by_b(lab);  // switch 2 (1 was the form-up), held by B
  // A withdraws it (no ack in time): B drops it and will not take its id again ...
  for (int k = 0;
       k < 600 && lab.b.step().switch_phase() != skein::daemon::FormationSwitch::Phase::idle; ++k)
    lab.tick();
  REQUIRE(lab.b.step().switch_phase() == skein::daemon::FormationSwitch::Phase::idle);
  hand_share(lab, sw);
  lab.tick();
  lab.tick();
  CHECK(lab.b.step().switch_phase() == skein::daemon::FormationSwitch::Phase::idle);
  // ... unless A restarted: its seq starts again, its ids repeat.
  lab.share.seq = 1;
  hand_share(lab, sw);
  lab.tick();
  CHECK(lab.b.step().switch_phase() == skein::daemon::FormationSwitch::Phase::switch_held);
  CHECK(lab.b.out().follower.switch_ack == sw.id);
}

TEST_CASE("cross switch: B landed (no active drone) does not block A's switch") {
  Lab lab;
  lab.fly();
  REQUIRE(lab.b.request(OpKind::land, "").accepted);
  lab.run(10.0);
  REQUIRE(lab.b.step().supervisor().state() != FleetState::flying);
  for (std::size_t i = 0; i < lab.state.n; ++i) REQUIRE_FALSE(lab.state.drone[i].active);
  const OpReply r = lab.request(OpKind::formation, "wide");
  CAPTURE(r.reason);
  CHECK(r.accepted);
  CHECK(std::string(r.reason).find("switching to wide") != std::string::npos);
}

// Issue 15's missed ack: a B drone far from its slot (in the flight test: slow to take off, so
// B's form-up began late) makes B's form-up fly on after both fleets are `flying`. B holds no
// switch meanwhile; A waited the whole ack timeout and refused "did not acknowledge". Now B's
// state carries its form-up's time left and A refuses at once, naming it; after the form-up
// the switch goes. B plans its own form-up here (it never saw A's form-up mark, as in a late
// join): a joint form-up would keep A's own followers forming up as long as B's.
TEST_CASE("cross switch: B still forming up -> A refuses at once naming it, then switches") {
  Lab lab;
  lab.marking = false;
  lab.b.drone(0).p = Vec3(-0.9, -3.0, 0);  // its way to its slot clears A's uav2 (B's check)
  lab.b.drone(1).p = Vec3(-9.5, -8.0, 0);  // far from its slot: a long form-up
  lab.run(0.3);
  REQUIRE(lab.a.request(OpKind::start, "tri", "hover").accepted);
  for (int k = 0; k < 2000 && (lab.a.step().supervisor().state() != FleetState::flying ||
                               lab.b.step().supervisor().state() != FleetState::flying);
       ++k)
    lab.tick();
  REQUIRE(lab.a.step().supervisor().state() == FleetState::flying);
  REQUIRE(lab.b.step().supervisor().state() == FleetState::flying);
  // A's own form-up (planned after its wait for B, kFormupReady_s) ends first.
  for (int k = 0;
       k < 2000 && lab.a.step().switch_phase() != skein::daemon::FormationSwitch::Phase::idle; ++k)
    lab.tick();
  REQUIRE(lab.a.step().switch_phase() == skein::daemon::FormationSwitch::Phase::idle);
  REQUIRE(lab.b.step().switch_phase() == skein::daemon::FormationSwitch::Phase::formup_flying);
  const double left = lab.b.out().follower.formup_left_s;
  CAPTURE(left);
  REQUIRE(left > 0.5);
  CHECK(lab.b.out().fleet.formup_left_s == Approx(left));
  const auto before = lab.slots();
  const double t0 = lab.a.t();
  const OpReply r = lab.request(OpKind::formation, "wide");
  CHECK_FALSE(r.accepted);
  const std::string why = r.reason;
  CAPTURE(why);
  CHECK(why.find("follower daemon lab-b is still forming up (") == 0);
  CHECK(why.find(" s left): nobody moved") != std::string::npos);
  CHECK(lab.a.t() - t0 < 0.5);  // at once: not after the ack timeout
  // B said why it held nothing (an event), and nobody moved.
  const auto after = lab.slots();
  for (std::size_t i = 0; i < 3; ++i) CHECK(same(after[i], before[i]));
  // The form-up over (its time left counted down to 0), the same request switches.
  lab.run(left + 0.2);
  CHECK(lab.b.out().follower.formup_left_s == 0.0);
  CHECK(lab.b.step().switch_phase() == skein::daemon::FormationSwitch::Phase::idle);
  const OpReply r2 = lab.request(OpKind::formation, "wide");
  CAPTURE(r2.reason);
  CHECK(r2.accepted);
}
