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

#include "fake_lab.hpp"

using skein::core::FleetState;
using skein::core::Slot;
using skein::core::Vec3;
using skein::daemon::OpKind;
using skein::daemon::OpReply;
using skein::daemon::OpRequest;
using skein::test::FakeLab;

namespace {

// The one formation "tri" (uav2..uav4 behind the leader) and "wide", a column behind it.
const std::vector<Slot>& tri_slots() {
  static const std::vector<Slot> s = skein::core::make_triangle(3, 1.0).slots;
  return s;
}
const std::vector<Slot> kWide = {Slot{-1.0, 0, 0, 0}, Slot{-2.0, 0, 0, 0}, Slot{-3.0, 0, 0, 0}};

skein::config::FormationSpec listed(const char* name, std::vector<std::string> drones,
                                    std::vector<Slot> slots) {
  skein::config::FormationSpec f;
  f.name = name;
  f.drones = std::move(drones);
  f.slots = std::move(slots);
  return f;
}

// A: uav1 (leader) and uav2; its formations name B's uav3 and uav4 too.
std::unique_ptr<skein::config::Config> leader_config() {
  auto c = skein::test::make_config(2);
  c->dds.enabled = true;
  c->dds.daemon_id = "lab-a";
  c->dds.follower_daemons = {"lab-b"};
  c->formations.clear();
  c->formations.push_back(listed("tri", {"uav2", "uav3", "uav4"}, tri_slots()));
  c->formations.push_back(listed("wide", {"uav2", "uav3", "uav4"}, kWide));
  return c;
}

// B: uav3 and uav4, its part of "tri" (split by hand, as in the two-daemon flight).
std::unique_ptr<skein::config::Config> follower_config() {
  auto c = skein::test::make_config(2);
  c->drones[0].name = "uav3";
  c->drones[1].name = "uav4";
  c->dds.enabled = true;
  c->dds.daemon_id = "lab-b";
  c->dds.remote_leader = "uav1";
  c->formations.clear();
  c->formations.push_back(listed("tri", {"uav3", "uav4"}, {tri_slots()[1], tri_slots()[2]}));
  return c;
}

struct Lab {
  FakeLab a{2, leader_config()};
  FakeLab b{2, follower_config()};
  skein::core::RemoteLeaderSample share;
  skein::core::FollowerSample state;  // B's, as A receives it
  bool sharing = true;                // A's share reaches B
  bool reporting = true;              // B's state reaches A
  bool acking = true;                 // B's ack reaches A

  Lab() {
    b.remote_leader = &share;
    a.followers = std::span(&state, 1);
    // B's drones stand clear of A's on the ground (A's: (0, -1), (-1, 0)).
    b.drone(0).p = Vec3(-1.5, 1.5, 0);
    b.drone(1).p = Vec3(-2.5, -2.0, 0);
  }
  void tick(std::vector<OpRequest> ops = {}) {
    a.tick(std::move(ops));
    if (sharing) {
      const auto& L = a.step().supervisor().drone(0);
      const auto& d = a.drone(0);
      share.position[0] = d.p.x();
      share.position[1] = d.p.y();
      share.position[2] = d.p.z();
      share.yaw = d.yaw;
      for (int k = 0; k < 3; ++k) share.velocity[k] = L.velocity[k];
      share.fleet = a.step().supervisor().state();
      share.flight = d.flight;
      share.leader_tracked = L.pose_ok;
      std::strcpy(share.formation, a.out().fleet.formation);
      std::strcpy(share.source, "lab-a");
      // Captured at a.t(), sent at once, received one tick later (its age counts).
      share.receive_ns = static_cast<std::int64_t>((a.t() + FakeLab::kDt) * 1e9);
      share.age_at_send_ns = static_cast<std::int64_t>(FakeLab::kDt * 1e9);
      share.sw = a.out().shared_switch;
      share.sw.start_offset_s = share.sw.start_s - a.t();  // the bridge's offset from capture
      ++share.seq;
    }
    b.tick();
    if (reporting) {
      const std::uint32_t held = state.switch_ack;
      state = b.out().follower;
      if (!acking) state.switch_ack = held;
      state.receive_ns = static_cast<std::int64_t>((b.t() + FakeLab::kDt) * 1e9);
    }
  }
  void run(double s) {
    for (int k = 0; k < static_cast<int>(s / FakeLab::kDt + 0.5); ++k) tick();
  }
  // A's request, ticking both daemons until its reply (up to `limit` s).
  OpReply request(OpKind kind, const char* arg, double limit = 4.0) {
    OpRequest r;
    r.id = ++next_id;
    r.kind = kind;
    skein::daemon::set_field(r.arg, arg);
    a.replies.clear();
    tick({r});
    for (int k = 0; k < static_cast<int>(limit / FakeLab::kDt); ++k) {
      for (const auto& rep : a.replies)
        if (rep.id == r.id) return rep;
      tick();
    }
    return OpReply{};
  }
  // The three followers' world positions (actual) and set-points.
  std::array<Vec3, 3> positions() { return {a.drone(1).p, b.drone(0).p, b.drone(1).p}; }
  std::array<Vec3, 3> setpoints() {
    const auto sp = [](const skein::daemon::DroneView& v) {
      return Vec3(v.setpoint[0], v.setpoint[1], v.setpoint[2]);
    };
    return {sp(a.out().views[1]), sp(b.out().views[0]), sp(b.out().views[1])};
  }
  // Where slot s is in the world around A's leader now.
  Vec3 world(const Slot& s) {
    const auto& L = a.drone(0);
    return L.p + Vec3(std::cos(L.yaw) * s.lx - std::sin(L.yaw) * s.ly,
                      std::sin(L.yaw) * s.lx + std::cos(L.yaw) * s.ly, s.dz);
  }
  std::array<Slot, 3> slots() { return {a.step().slot(1), b.step().slot(0), b.step().slot(1)}; }
  void fly() {
    run(0.3);
    REQUIRE(a.request(OpKind::start, "tri", "hover").accepted);
    run(20.0);
    REQUIRE(a.step().supervisor().state() == FleetState::flying);
    REQUIRE(b.step().supervisor().state() == FleetState::flying);
  }
  std::uint64_t next_id = 1000;
};

double min_pair(const std::array<Vec3, 3>& p) {
  double m = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < 3; ++i)
    for (std::size_t j = i + 1; j < 3; ++j) m = std::min(m, (p[i] - p[j]).norm());
  return m;
}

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
  CHECK(std::string(r.reason) ==
        "follower daemon lab-b did not acknowledge switch 1 within 2.0 s: nobody moved");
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

TEST_CASE("cross switch: B's own formation request is refused naming A's daemon") {
  Lab lab;
  lab.fly();
  const auto r = lab.b.request(OpKind::formation, "tri");
  CHECK_FALSE(r.accepted);
  CHECK(std::string(r.reason).find("the authority for formation switches: send it to daemon "
                                   "lab-a") != std::string::npos);
}
