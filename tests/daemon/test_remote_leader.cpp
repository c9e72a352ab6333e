// A follower daemon through the real ControlStep (dds.remote_leader): daemon B's drones follow a
// leader flown by daemon A (another FakeLab on the same clock), whose state reaches B as the
// share would carry it. B takes off with A, forms on A's leader, lands with A; a share that
// stops holds B's fleet, then lands it.
#include <catch2/catch.hpp>

#include <cstring>

#include "fake_lab.hpp"

using skein::core::DroneMode;
using skein::core::FleetState;
using skein::daemon::OpKind;
using skein::test::FakeLab;

namespace {

// B: uav2 and uav3 (the "tri" slots of make_config(3)), following uav1 flown elsewhere.
std::unique_ptr<skein::config::Config> follower_config() {
  auto c = skein::test::make_config(3);
  c->drones.erase(c->drones.begin());
  c->dds.enabled = true;
  c->dds.remote_leader = "uav1";
  return c;
}

// A: uav1 alone, the same formation names (its own part of them: no followers).
std::unique_ptr<skein::config::Config> leader_config() {
  auto c = skein::test::make_config(1);
  c->dds.enabled = true;
  return c;
}

struct TwoDaemons {
  FakeLab a{1, leader_config()};
  FakeLab b{2, follower_config()};
  skein::core::RemoteLeaderSample share;
  bool sharing = true;

  TwoDaemons() {
    b.remote_leader = &share;
    // B's drones stand clear of A's leader on the ground (A's uav1 stands at (0, -0.5)).
    b.drone(0).p = skein::core::Vec3(-1.5, 1.0, 0);
    b.drone(1).p = skein::core::Vec3(-1.5, -2.0, 0);
  }
  // The share as A's bridge fills it from A's views, arriving at once (age 0).
  void tick() {
    a.tick();
    if (sharing) {
      share_leader(a, share);
      std::strcpy(share.formation, "tri");
      share.receive_ns = static_cast<std::int64_t>((a.t() + FakeLab::kDt) * 1e9);
      ++share.seq;
    }
    b.tick();
  }
  void run(double s) {
    for (int k = 0; k < static_cast<int>(s / FakeLab::kDt + 0.5); ++k) tick();
  }
  // B's follower i: its distance from its slot around A's leader.
  double slot_error(std::size_t i) {
    const auto& L = a.drone(0);
    const auto& s = b.step().slot(i);
    const skein::core::Vec3 want =
        L.p + skein::core::Vec3(std::cos(L.yaw) * s.lx - std::sin(L.yaw) * s.ly,
                                std::sin(L.yaw) * s.lx + std::cos(L.yaw) * s.ly, s.dz);
    return (b.drone(i).p - want).norm();
  }
};

}  // namespace

TEST_CASE("remote leader: B refuses start and formation of its own") {
  TwoDaemons lab;
  lab.run(0.2);
  const auto r = lab.b.request(OpKind::start);
  CHECK_FALSE(r.accepted);
  CHECK(std::string(r.reason).find("uav1 is flown by another daemon") != std::string::npos);
  CHECK(lab.b.step().supervisor().state() == FleetState::idle);
}

TEST_CASE("remote leader: B takes off with A, forms on A's leader, lands with A") {
  TwoDaemons lab;
  lab.run(0.2);
  REQUIRE(lab.a.request(OpKind::start, "tri", "circle").accepted);
  lab.run(0.1);
  CHECK(lab.b.step().supervisor().state() == FleetState::taking_off);
  lab.run(15.0);
  REQUIRE(lab.a.step().supervisor().state() == FleetState::flying);
  REQUIRE(lab.b.step().supervisor().state() == FleetState::flying);
  CHECK(std::string(lab.b.out().fleet.formation) == "tri");
  lab.run(10.0);  // A's leader on its circle: B's followers in their slots around it
  // The same mission by one daemon flying all three: B's followers as close to their slots.
  FakeLab one(3);
  one.run(0.3);
  REQUIRE(one.request(OpKind::start, "tri", "circle").accepted);
  one.run(25.0);
  REQUIRE(one.step().supervisor().state() == FleetState::flying);
  for (std::size_t i = 0; i < 2; ++i) {
    CAPTURE(i);
    CHECK(lab.b.step().supervisor().drone(i).mode == DroneMode::form);
    const double single = (one.drone(i + 1).p - one.slot_world(i + 1)).norm();
    CAPTURE(single, lab.slot_error(i));
    CHECK(lab.slot_error(i) < single + 0.05);
  }
  REQUIRE(lab.a.request(OpKind::stop).accepted);
  lab.run(0.2);
  CHECK(lab.b.step().supervisor().state() == FleetState::landing);
  lab.run(5.0);
  CHECK(lab.b.drone(0).flight == skein::core::FlightStatus::landed);
  CHECK(lab.b.drone(1).flight == skein::core::FlightStatus::landed);
}

TEST_CASE("remote leader: a share that stops holds B's fleet, then lands it") {
  TwoDaemons lab;
  lab.run(0.2);
  REQUIRE(lab.a.request(OpKind::start, "tri", "hover").accepted);
  lab.run(20.0);
  REQUIRE(lab.b.step().supervisor().state() == FleetState::flying);
  lab.sharing = false;  // A killed, or the link cut
  const double cut = lab.b.t();
  while (lab.b.step().supervisor().state() == FleetState::flying && lab.b.t() - cut < 5) lab.tick();
  CHECK(lab.b.step().supervisor().state() == FleetState::holding);
  CHECK(lab.b.t() - cut == Approx(0.3).margin(0.05));  // leader_hold_timeout_s
  CHECK(lab.b.step().supervisor().drone(0).reason == skein::core::Reason::leader_lost);
  while (lab.b.step().supervisor().state() == FleetState::holding && lab.b.t() - cut < 5)
    lab.tick();
  CHECK(lab.b.step().supervisor().state() == FleetState::landing);
  CHECK(lab.b.t() - cut == Approx(2.0).margin(0.05));  // leader_land_timeout_s
}

TEST_CASE("remote leader: A with a silent follower daemon refuses formation switches naming it") {
  auto cfg = skein::test::make_config(3);
  cfg->dds.enabled = true;
  cfg->dds.follower_daemons = {"lab-b"};
  FakeLab a(3, std::move(cfg));
  REQUIRE(a.request(OpKind::start, "tri", "hover").accepted);
  a.run(20.0);
  REQUIRE(a.step().supervisor().state() == FleetState::flying);
  const auto r = a.request(OpKind::formation, "column");
  CHECK_FALSE(r.accepted);
  CHECK(std::string(r.reason) == "follower daemon lab-b is silent (no state received)");
  CHECK(a.step().supervisor().state() == FleetState::flying);
  CHECK(std::string(a.out().fleet.formation) == "tri");
}

// A late join: B hears nothing until A is flying (B started after A took off). B's drones take
// off where they stand, climb, then form up on A's flying leader and fly in their slots: as
// close to them as B's drones of a flight B took off with (the same A, tick for tick).
TEST_CASE(
    "remote leader: B started while A flies takes off where it stands then forms on A's leader") {
  TwoDaemons late, joint;
  late.sharing = false;  // B up, nothing heard yet: A's share starts reaching B later
  for (TwoDaemons* lab : {&late, &joint}) {
    lab->run(0.2);
    REQUIRE(lab->a.request(OpKind::start, "tri", "circle").accepted);
    lab->run(15.0);
    REQUIRE(lab->a.step().supervisor().state() == FleetState::flying);
  }
  REQUIRE(late.b.step().supervisor().state() == FleetState::idle);
  const skein::core::Vec3 ground0 = late.b.drone(0).p, ground1 = late.b.drone(1).p;
  late.sharing = true;  // B joins
  late.tick();
  joint.tick();
  CHECK(late.b.step().supervisor().state() == FleetState::taking_off);
  CHECK(late.b.step().supervisor().launched() == 2U);  // the leader up: B's first drone launched
  // Taking off where they stand: straight up, no horizontal motion until the climb is done.
  while (late.b.step().supervisor().state() == FleetState::taking_off && late.b.t() < 200) {
    late.tick();
    joint.tick();
  }
  CHECK(late.b.step().supervisor().state() == FleetState::forming);
  CHECK(late.b.drone(0).p.z() > 0.5);
  CHECK(std::hypot(late.b.drone(0).p.x() - ground0.x(), late.b.drone(0).p.y() - ground0.y()) <
        0.01);
  CHECK(std::hypot(late.b.drone(1).p.x() - ground1.x(), late.b.drone(1).p.y() - ground1.y()) <
        0.01);
  for (int k = 0; k < static_cast<int>(15.0 / FakeLab::kDt); ++k) {
    late.tick();
    joint.tick();
  }
  REQUIRE(late.a.step().supervisor().state() == FleetState::flying);
  CHECK(late.b.step().supervisor().state() == FleetState::flying);
  CHECK(std::string(late.b.out().fleet.formation) == "tri");
  for (std::size_t i = 0; i < 2; ++i) {
    CAPTURE(i, late.slot_error(i), joint.slot_error(i));
    CHECK(late.b.step().supervisor().drone(i).mode == DroneMode::form);
    CHECK(late.slot_error(i) < joint.slot_error(i) + 0.05);
  }
}

// B landed by a share that stopped does not take off again on its own when the share comes back
// into the same flight (A still flying); once A's flight is over, B follows A's next one.
TEST_CASE("remote leader: B landed for a lost leader does not rejoin that flight on its own") {
  TwoDaemons lab;
  lab.run(0.2);
  REQUIRE(lab.a.request(OpKind::start, "tri", "hover").accepted);
  lab.run(20.0);
  REQUIRE(lab.b.step().supervisor().state() == FleetState::flying);
  lab.sharing = false;  // the link cut
  lab.run(5.0);
  REQUIRE(lab.b.drone(0).flight == skein::core::FlightStatus::landed);
  lab.sharing = true;  // the link back, A flying on
  lab.run(10.0);
  REQUIRE(lab.a.step().supervisor().state() == FleetState::flying);
  // B's fleet stays "landing" while the remote leader it counts is airborne (the supervisor's
  // landing -> landed waits for every drone it holds, the remote leader too): it never starts.
  const FleetState b = lab.b.step().supervisor().state();
  CAPTURE(skein::core::to_string(b));
  CHECK((b == FleetState::landing || b == FleetState::landed || b == FleetState::idle));
  CHECK(lab.b.drone(0).flight == skein::core::FlightStatus::landed);
  CHECK(lab.b.drone(1).flight == skein::core::FlightStatus::landed);
  // A's flight ends; its next one is B's again.
  REQUIRE(lab.a.request(OpKind::stop).accepted);
  lab.run(8.0);
  REQUIRE(lab.a.step().supervisor().state() == FleetState::idle);
  REQUIRE(lab.a.request(OpKind::start, "tri", "hover").accepted);
  lab.run(0.2);
  CHECK(lab.b.step().supervisor().state() == FleetState::taking_off);
}
