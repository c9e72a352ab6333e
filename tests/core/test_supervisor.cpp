// Supervisor rules, each from scripted inputs on a fake clock (no threads, no sockets).
#include <catch2/catch.hpp>

#include <array>
#include <string>

#include "skein/core/supervisor.hpp"

using namespace skein::core;

namespace {

// Three drones: uav1 (leader, index 0), uav2, uav3. Poses are sampled "now" on every tick unless a
// drone's mocap is switched off.
struct Lab {
  SupervisorParams p;
  Supervisor sup;
  std::array<DroneInput, 3> in{};
  std::array<bool, 3> mocap{true, true, true};
  double t = 0.0;
  static constexpr double dt = 0.02;

  // These rules' tests take off all at once (staggered takeoff: test_takeoff_identity.cpp).
  static SupervisorParams all_at_once(SupervisorParams q) {
    q.checks.staggered_takeoff = false;
    return q;
  }
  explicit Lab(SupervisorParams params = {})
      : p(all_at_once(params)), sup(p, {"uav1", "uav2", "uav3"}, 0) {
    for (std::size_t i = 0; i < 3; ++i) {
      in[i].link = LinkState::ok;
      in[i].flight = FlightStatus::landed;
      in[i].battery_pct = 90;
      in[i].sample_valid = true;
      in[i].position = Vec3(0.0, -1.0 + static_cast<double>(i), 0.0);
      in[i].binding.state = BindState::bound_by_name;  // the default is `waiting`: not bound
    }
    tick();
  }
  void tick() {
    t += dt;
    for (std::size_t i = 0; i < 3; ++i)
      if (mocap[i]) {
        in[i].has_sample = true;
        in[i].sample_time_s = t;
      }
    sup.step(in, t);
  }
  void run(double seconds) {
    const int n = static_cast<int>(seconds / dt + 0.5);
    for (int k = 0; k < n; ++k) tick();
  }
  bool command(CommandKind k, int drone = -1, double dur = 0.0, std::string* why = nullptr) {
    Command c;
    c.kind = k;
    c.drone = drone;
    c.switch_duration_s = dur;
    char reason[160] = {};
    const bool ok = sup.check(c, reason);
    if (why) *why = reason;
    if (ok) sup.apply(c, t);
    return ok;
  }
  const DroneStatus& d(std::size_t i) const { return sup.drone(i); }
  void all_flight(FlightStatus f) {
    for (auto& x : in) x.flight = f;
  }
  // start -> takeoff acks -> forming -> flying, drones at altitude 1 m.
  void fly() {
    REQUIRE(command(CommandKind::start));
    tick();
    all_flight(FlightStatus::taking_off);
    for (int k = 0; k < 25; ++k) {  // climb to 1 m at 2 m/s: plausible poses
      for (auto& x : in) x.position.z() += 1.0 / 25;
      tick();
    }
    all_flight(FlightStatus::flying);
    tick();
    REQUIRE(sup.state() == FleetState::forming);
    run(p.form_up_s + 0.1);
    REQUIRE(sup.state() == FleetState::flying);
  }
};

}  // namespace

TEST_CASE("supervisor: start takes off all, forms up, then the leader tracks") {
  Lab lab;
  REQUIRE(lab.sup.state() == FleetState::idle);
  REQUIRE(lab.command(CommandKind::start));
  REQUIRE(lab.sup.state() == FleetState::taking_off);
  lab.tick();
  for (std::size_t i = 0; i < 3; ++i) {
    CHECK(lab.d(i).mode == DroneMode::takeoff);
    CHECK(lab.d(i).action == Action::takeoff);
    CHECK(lab.d(i).action_seq == 1);
  }
  lab.all_flight(FlightStatus::taking_off);
  lab.run(1.0);
  CHECK(lab.sup.state() == FleetState::taking_off);
  CHECK(lab.d(1).action_seq == 1);  // takeoff requested once, not per tick
  for (auto& x : lab.in) x.position.z() = 1.0;
  lab.in[0].flight = FlightStatus::flying;
  lab.tick();
  CHECK(lab.sup.state() == FleetState::taking_off);
  CHECK(lab.d(0).mode == DroneMode::hold);  // up first: waits in place for the others
  lab.all_flight(FlightStatus::flying);
  lab.tick();
  REQUIRE(lab.sup.state() == FleetState::forming);
  CHECK(lab.d(0).mode == DroneMode::track);
  CHECK(lab.d(1).mode == DroneMode::form);
  CHECK(lab.d(2).mode == DroneMode::form);
  lab.run(lab.p.form_up_s / 2);
  CHECK(lab.sup.state() == FleetState::forming);
  CHECK(lab.sup.trajectory_time() == 0.0);
  lab.run(lab.p.form_up_s / 2 + 0.1);
  REQUIRE(lab.sup.state() == FleetState::flying);
  const double tt = lab.sup.trajectory_time();
  lab.run(1.0);
  CHECK(lab.sup.trajectory_time() == Approx(tt + 1.0).margin(1e-6));
}

TEST_CASE("supervisor: refusals leave the state untouched") {
  Lab lab;
  std::string why;
  CHECK_FALSE(lab.command(CommandKind::formation, -1, 1.0, &why));
  CHECK(why.find("only while flying") != std::string::npos);
  CHECK_FALSE(lab.command(CommandKind::hold, -1, 0, &why));
  CHECK_FALSE(lab.command(CommandKind::trajectory, -1, 0, &why));
  CHECK_FALSE(lab.command(CommandKind::land, -1, 0, &why));
  CHECK(why == "nothing is flying");
  CHECK_FALSE(lab.command(CommandKind::land, 7, 0, &why));
  CHECK(why == "land: no such drone");
  CHECK(lab.sup.state() == FleetState::idle);

  lab.in[2].link = LinkState::connecting;
  lab.tick();
  CHECK_FALSE(lab.command(CommandKind::start, -1, 0, &why));
  CHECK(why == "cannot start: uav3 link is connecting");
  lab.in[2].link = LinkState::ok;
  lab.in[1].battery_pct = 10;
  lab.tick();
  CHECK_FALSE(lab.command(CommandKind::start, -1, 0, &why));
  CHECK(why.find("uav2 battery 10%") != std::string::npos);
  lab.in[1].battery_pct = 90;
  lab.mocap[0] = false;
  lab.run(1.0);
  CHECK_FALSE(lab.command(CommandKind::start, -1, 0, &why));
  CHECK(why == "cannot start: uav1 has no fresh mocap pose");
  lab.mocap[0] = true;
  lab.tick();
  REQUIRE(lab.command(CommandKind::start));
  CHECK_FALSE(lab.command(CommandKind::start, -1, 0, &why));  // second start
  CHECK(why.find("taking_off") != std::string::npos);
  CHECK(lab.sup.state() == FleetState::taking_off);
}

TEST_CASE("supervisor: formation switch while flying, then back to flying") {
  Lab lab;
  lab.fly();
  std::string why;
  REQUIRE(lab.command(CommandKind::formation, -1, 2.0));
  CHECK(lab.sup.state() == FleetState::switching);
  CHECK_FALSE(lab.command(CommandKind::formation, -1, 2.0, &why));  // one switch at a time
  CHECK_FALSE(lab.command(CommandKind::trajectory, -1, 0, &why));
  lab.run(1.0);
  CHECK(lab.sup.state() == FleetState::switching);
  CHECK(lab.d(1).mode == DroneMode::form);
  lab.run(1.1);
  CHECK(lab.sup.state() == FleetState::flying);
}

TEST_CASE("supervisor: follower mocap lost -> hover, then land, the formation continues") {
  Lab lab;
  lab.fly();
  lab.mocap[2] = false;
  lab.run(lab.p.mocap_hover_timeout_s - 0.1);
  CHECK(lab.d(2).mode == DroneMode::form);
  lab.run(0.2);
  CHECK(lab.d(2).mode == DroneMode::hover);
  CHECK(lab.d(2).reason == Reason::mocap_lost);
  CHECK_FALSE(lab.d(2).retired);
  lab.run(lab.p.mocap_land_timeout_s);
  CHECK(lab.d(2).mode == DroneMode::land);
  CHECK(lab.d(2).action == Action::land);
  CHECK(lab.d(2).retired);
  CHECK(lab.sup.state() == FleetState::flying);
  CHECK(lab.d(0).mode == DroneMode::track);
  CHECK(lab.d(1).mode == DroneMode::form);
  lab.in[2].flight = FlightStatus::landed;
  lab.tick();
  CHECK(lab.d(2).mode == DroneMode::off);
  CHECK(lab.sup.state() == FleetState::flying);
}

TEST_CASE("supervisor: leader lost -> everyone holds, back -> resume, too long -> land all") {
  Lab lab;
  lab.fly();
  lab.mocap[0] = false;
  lab.run(lab.p.leader_hold_timeout_s + 0.1);
  REQUIRE(lab.sup.state() == FleetState::holding);
  CHECK(lab.sup.hold_reason() == Reason::leader_lost);
  CHECK(lab.d(1).mode == DroneMode::hold);
  CHECK(lab.d(1).hold_position.isApprox(lab.in[1].position));
  CHECK(lab.d(2).mode == DroneMode::hold);
  CHECK(lab.d(0).mode == DroneMode::hover);  // no pose for the leader itself
  const double tt = lab.sup.trajectory_time();
  lab.mocap[0] = true;
  lab.tick();
  CHECK(lab.sup.state() == FleetState::flying);
  CHECK(lab.sup.trajectory_time() == Approx(tt).margin(0.03));  // paused while holding

  lab.mocap[0] = false;
  lab.run(lab.p.leader_land_timeout_s + 0.1);
  CHECK(lab.sup.state() == FleetState::landing);
  for (std::size_t i = 0; i < 3; ++i) CHECK(lab.d(i).mode == DroneMode::land);
  CHECK(lab.d(1).action == Action::land);
}

TEST_CASE("supervisor: leaving or about to leave the geofence lands that drone") {
  Lab lab;
  lab.fly();
  lab.in[1].position = Vec3(0, 0, 2.0);  // inside
  lab.tick();
  lab.tick();
  CHECK_FALSE(lab.d(1).retired);
  // about to leave: still inside, but moving up at ~2 m/s (2.0 + 0.5 s * v > 2.5)
  for (int k = 0; k < 10; ++k) {
    lab.in[1].position.z() += 2.0 * Lab::dt;
    lab.tick();
    if (lab.d(1).retired) break;
  }
  CHECK(lab.d(1).retired);
  CHECK(lab.d(1).position.z() < lab.p.geofence_max.z());
  CHECK(lab.d(1).mode == DroneMode::land);
  CHECK(lab.d(1).reason == Reason::geofence);
  CHECK(lab.sup.state() == FleetState::flying);

  // out of the box (x beyond +3): the leader leaving lands every drone
  Lab lab2;
  lab2.fly();
  lab2.in[0].position.x() = 3.01;
  lab2.run(0.2);  // within max_speed: a plausible pose
  CHECK(lab2.d(0).reason == Reason::geofence);
  CHECK(lab2.sup.state() == FleetState::landing);
}

TEST_CASE("supervisor: too close -> the lower-priority drone keeps clear") {
  Lab lab;
  lab.fly();
  // uav3 (index 2) drifts next to uav2 (index 1): uav3 stops, uav2 keeps forming.
  lab.in[2].position = lab.in[1].position + Vec3(0.3, 0, 0);
  lab.run(0.5);
  CHECK(lab.d(2).mode == DroneMode::keep_clear);
  CHECK(lab.d(2).reason == Reason::separation);
  CHECK(lab.d(2).avoid_point.isApprox(lab.in[1].position));  // what to back off from
  CHECK(lab.d(1).mode == DroneMode::form);
  // uav2 next to the leader: the follower yields, never the leader.
  lab.in[2].position = Vec3(0, 1.0, 1.0);
  lab.in[1].position = lab.in[0].position + Vec3(0, 0.4, 0);
  lab.run(0.5);
  CHECK(lab.d(1).mode == DroneMode::keep_clear);
  CHECK(lab.d(0).mode == DroneMode::track);
  CHECK(lab.d(2).mode == DroneMode::form);
  lab.in[1].position = lab.in[0].position + Vec3(0, -1.0, 0);
  lab.run(0.5);
  CHECK(lab.d(1).mode == DroneMode::form);
}

TEST_CASE("supervisor: low battery lands that drone only") {
  Lab lab;
  lab.fly();
  lab.in[2].battery_pct = lab.p.battery_floor_pct - 1;
  lab.tick();
  CHECK(lab.d(2).mode == DroneMode::land);
  CHECK(lab.d(2).reason == Reason::battery);
  CHECK(lab.sup.state() == FleetState::flying);
  CHECK(lab.d(1).mode == DroneMode::form);
  // the leader's battery: the formation cannot go on
  lab.in[0].battery_pct = 5;
  lab.tick();
  lab.tick();
  CHECK(lab.sup.state() == FleetState::landing);
}

TEST_CASE("supervisor: link lost -> uncontrolled obstacle, others keep clear of it") {
  Lab lab;
  lab.fly();
  lab.in[1].link = LinkState::lost;
  lab.tick();
  CHECK(lab.d(1).mode == DroneMode::off);
  CHECK(lab.d(1).reason == Reason::link_lost);
  CHECK(lab.d(1).retired);
  CHECK(lab.sup.state() == FleetState::flying);
  // the leader (higher priority than everyone) still yields to an uncontrolled drone
  lab.in[0].position = lab.in[1].position + Vec3(0.2, 0.2, 0);
  lab.run(0.3);
  CHECK(lab.d(0).mode == DroneMode::keep_clear);
  lab.in[0].position = lab.in[1].position + Vec3(0.0, 1.0, 0);
  lab.run(0.5);
  CHECK(lab.d(0).mode == DroneMode::track);
  // the link comes back while it still flies: land it
  lab.in[1].link = LinkState::ok;
  lab.tick();
  CHECK(lab.d(1).mode == DroneMode::land);
  CHECK(lab.d(1).reason == Reason::link_back);
}

TEST_CASE("supervisor: land all (the SIGTERM path) -> landing -> landed -> idle") {
  Lab lab;
  lab.fly();
  REQUIRE(lab.command(CommandKind::land));
  lab.tick();
  CHECK(lab.sup.state() == FleetState::landing);
  std::array<std::uint32_t, 3> seq{};
  for (std::size_t i = 0; i < 3; ++i) {
    CHECK(lab.d(i).action == Action::land);
    seq[i] = lab.d(i).action_seq;
  }
  lab.all_flight(FlightStatus::landing);
  lab.run(1.0);
  for (std::size_t i = 0; i < 3; ++i) CHECK(lab.d(i).action_seq == seq[i]);
  lab.in[0].flight = FlightStatus::flying;  // a land that did not take: retried after land_retry_s
  lab.run(lab.p.land_retry_s + 0.1);
  CHECK(lab.d(0).action_seq == seq[0] + 1);
  lab.all_flight(FlightStatus::landed);
  lab.tick();
  CHECK(lab.sup.state() == FleetState::landed);
  lab.run(lab.p.landed_dwell_s + 0.1);
  CHECK(lab.sup.state() == FleetState::idle);
}

TEST_CASE("supervisor: operator land of one follower, stop lands all") {
  Lab lab;
  lab.fly();
  std::string why;
  REQUIRE(lab.command(CommandKind::land, 2));
  lab.tick();
  CHECK(lab.d(2).mode == DroneMode::land);
  CHECK(lab.d(2).reason == Reason::operator_land);
  CHECK_FALSE(lab.command(CommandKind::land, 2, 0, &why));
  CHECK(why == "uav3 is already landing");
  CHECK(lab.sup.state() == FleetState::flying);
  REQUIRE(lab.command(CommandKind::stop));
  CHECK(lab.sup.state() == FleetState::landing);
}

TEST_CASE("supervisor: a drone found flying at start is held in place, then landed") {
  Lab lab;
  lab.in[1].flight = FlightStatus::flying;
  lab.in[1].position = Vec3(0.5, 0.5, 1.2);
  lab.run(0.2);  // the first pose seeds the track even though it jumped
  CHECK(lab.sup.state() == FleetState::idle);
  CHECK(lab.d(1).mode == DroneMode::hold);
  CHECK(lab.d(1).reason == Reason::stray);
  std::string why;
  CHECK_FALSE(lab.command(CommandKind::start, -1, 0, &why));
  CHECK(why.find("uav2 is airborne") != std::string::npos);
  lab.run(lab.p.stray_hold_s);
  CHECK(lab.d(1).mode == DroneMode::land);
  CHECK(lab.d(1).action == Action::land);
  CHECK(lab.d(0).mode == DroneMode::off);
}

TEST_CASE("supervisor: implausible poses are rejected, counted, and treated as a dropout") {
  SupervisorParams p;
  p.reseed_count = 1000;  // never re-seed in this case
  Lab lab(p);
  lab.fly();
  const Vec3 good = lab.in[1].position;
  // one outlier 1 m away in one tick (50 m/s): rejected
  lab.in[1].position = good + Vec3(1.0, 0, 0);
  lab.tick();
  CHECK(lab.d(1).rejected_poses == 1);
  CHECK(lab.d(1).position.isApprox(good));
  lab.in[1].position = good;
  lab.tick();
  CHECK(lab.d(1).rejected_poses == 1);
  // a tilt no Tello can fly: rejected
  lab.in[1].orientation = Quat(Eigen::AngleAxisd(1.5, Vec3::UnitX()));
  lab.tick();
  CHECK(lab.d(1).rejected_poses == 2);
  lab.in[1].orientation = Quat::Identity();
  // a stream of implausible poses is a dropout: hover after the hover timeout
  lab.in[1].position = good + Vec3(1.5, 0, 0);
  lab.run(lab.p.mocap_hover_timeout_s + 0.1);
  CHECK(lab.d(1).mode == DroneMode::hover);
  CHECK(lab.d(1).reason == Reason::mocap_lost);
}

TEST_CASE("supervisor: a consistent relocation re-seeds the track") {
  Lab lab;
  lab.fly();
  const Vec3 moved = lab.in[1].position + Vec3(1.0, 0, 0);
  lab.in[1].position = moved;
  for (int k = 0; k < lab.p.reseed_count; ++k) lab.tick();
  CHECK(lab.d(1).rejected_poses == static_cast<std::uint64_t>(lab.p.reseed_count - 1));
  CHECK(lab.d(1).position.isApprox(moved));
  bool saw = false;
  for (const auto& e : lab.sup.events()) saw = saw || e.kind == SupervisorEvent::Kind::reseeded;
  CHECK(saw);
}

TEST_CASE("supervisor: emergency from any state, stop only after all are down") {
  Lab lab;
  lab.fly();
  REQUIRE(lab.command(CommandKind::emergency));
  CHECK(lab.sup.state() == FleetState::emergency);
  for (std::size_t i = 0; i < 3; ++i) {
    CHECK(lab.d(i).action == Action::emergency);
    CHECK(lab.d(i).mode == DroneMode::emergency);
  }
  std::string why;
  lab.tick();
  CHECK_FALSE(lab.command(CommandKind::stop, -1, 0, &why));
  CHECK(why.find("still airborne") != std::string::npos);
  lab.all_flight(FlightStatus::landed);
  lab.tick();
  REQUIRE(lab.command(CommandKind::stop));
  CHECK(lab.sup.state() == FleetState::idle);
}

TEST_CASE("supervisor: operator hold, then a trajectory change resumes through forming") {
  Lab lab;
  lab.fly();
  REQUIRE(lab.command(CommandKind::hold));
  lab.tick();
  CHECK(lab.sup.state() == FleetState::holding);
  for (std::size_t i = 0; i < 3; ++i) CHECK(lab.d(i).mode == DroneMode::hold);
  lab.mocap[0] = true;
  lab.run(3.0);
  CHECK(lab.sup.state() == FleetState::holding);  // an operator hold stays until told
  REQUIRE(lab.command(CommandKind::trajectory));
  CHECK(lab.sup.state() == FleetState::forming);
  CHECK(lab.sup.trajectory_time() == 0.0);
  lab.run(lab.p.form_up_s + 0.1);
  CHECK(lab.sup.state() == FleetState::flying);
}

TEST_CASE("supervisor: a takeoff that never completes lands everyone") {
  Lab lab;
  REQUIRE(lab.command(CommandKind::start));
  lab.tick();
  lab.in[0].flight = FlightStatus::flying;
  lab.in[1].flight = FlightStatus::flying;
  lab.in[2].flight = FlightStatus::taking_off;
  lab.run(lab.p.takeoff_timeout_s + 0.5);
  CHECK(lab.sup.state() == FleetState::landing);
  CHECK(lab.d(2).reason == Reason::takeoff_failed);
  CHECK(lab.d(0).mode == DroneMode::land);
}

TEST_CASE("supervisor: thresholds are configurable and swappable at run time") {
  SupervisorParams p;
  p.mocap_hover_timeout_s = 1.0;
  p.mocap_land_timeout_s = 3.0;
  Lab lab(p);
  lab.fly();
  lab.mocap[1] = false;
  lab.run(0.6);
  CHECK(lab.d(1).mode == DroneMode::form);  // the default 0.3 s would have hovered it
  SupervisorParams q = p;
  q.mocap_hover_timeout_s = 0.3;
  lab.sup.set_params(q);
  lab.tick();
  CHECK(lab.d(1).mode == DroneMode::hover);
}

TEST_CASE("supervisor: start is refused while a mocap body is not bound, with the reason") {
  Lab lab;
  std::string why;
  // Waiting for the server's model definitions.
  lab.in[1].binding.state = BindState::waiting;
  BindingState::set(lab.in[1].binding.name, "uav2");
  lab.tick();
  CHECK_FALSE(lab.command(CommandKind::start, -1, 0, &why));
  CHECK(why == "cannot start: uav2 mocap body 'uav2': no model definitions from the server yet");
  // The name is not in the definitions (the pose is fresh: the binding is what refuses).
  lab.in[1].binding.state = BindState::name_missing;
  lab.tick();
  REQUIRE(lab.d(1).pose_ok);
  CHECK_FALSE(lab.command(CommandKind::start, -1, 0, &why));
  CHECK(why == "cannot start: uav2 mocap body 'uav2' is not in the server's model definitions");
  // body_id and body_name disagree with the definitions.
  lab.in[1].binding.state = BindState::disagree;
  lab.in[1].binding.id = 12;
  BindingState::set(lab.in[1].binding.defined_name, "uav3");
  lab.tick();
  CHECK_FALSE(lab.command(CommandKind::start, -1, 0, &why));
  CHECK(why == "cannot start: uav2 mocap body_id 12 is 'uav3' in the definitions, not 'uav2'");
  // An id-only binding whose id is not defined.
  lab.in[1].binding.state = BindState::id_missing;
  lab.tick();
  CHECK_FALSE(lab.command(CommandKind::start, -1, 0, &why));
  CHECK(why == "cannot start: uav2 mocap body_id 12 is not in the server's model definitions");
  CHECK(lab.sup.state() == FleetState::idle);
  // Bound (by id or by name): start goes.
  lab.in[1].binding.state = BindState::bound_by_id;
  lab.tick();
  REQUIRE(lab.command(CommandKind::start, -1, 0, &why));
  CHECK(lab.sup.state() == FleetState::taking_off);
}

TEST_CASE("supervisor: a binding broken in flight alone makes the mocap-loss rules act") {
  Lab lab;
  lab.fly();
  // The definitions changed and uav3's name is gone (name_missing). Poses keep arriving here
  // (lab.mocap stays true), so only the binding input can make the supervisor act: it uses no
  // sample of an unbound body -> hover, then retired and landed; the others fly on.
  REQUIRE(lab.mocap[2]);
  lab.in[2].binding.state = BindState::name_missing;
  BindingState::set(lab.in[2].binding.name, "uav3");
  lab.run(lab.p.mocap_hover_timeout_s + 0.1);
  CHECK(lab.d(2).mode == DroneMode::hover);
  CHECK(lab.d(2).reason == Reason::mocap_lost);
  CHECK(lab.d(1).pose_ok);
  lab.run(lab.p.mocap_land_timeout_s);
  CHECK(lab.d(2).mode == DroneMode::land);
  CHECK(lab.d(2).retired);
  CHECK(lab.sup.state() == FleetState::flying);
}

TEST_CASE("supervisor: the default binding is not bound, so start is refused") {
  Lab lab;
  lab.in[0].binding = BindingState{};
  BindingState::set(lab.in[0].binding.name, "uav1");
  lab.tick();
  std::string why;
  CHECK_FALSE(lab.command(CommandKind::start, -1, 0, &why));
  CHECK(why == "cannot start: uav1 mocap body 'uav1': no model definitions from the server yet");
}

TEST_CASE(
    "supervisor: a stale external reference -> everyone holds, back -> resume, silent -> land") {
  Lab lab;
  lab.fly();
  double ref_t = lab.t;  // the reference's last sample
  auto tick_ref = [&](bool fresh) {
    if (fresh) ref_t = lab.t + Lab::dt;
    lab.sup.set_reference_age(lab.t + Lab::dt - ref_t);
    lab.tick();
  };
  for (int k = 0; k < 50; ++k) tick_ref(true);
  REQUIRE(lab.sup.state() == FleetState::flying);
  // Silent for just under the timeout: still flying (the mocap is fine all along).
  const int under = static_cast<int>(lab.p.reference_timeout_s / Lab::dt) - 2;
  for (int k = 0; k < under; ++k) tick_ref(false);
  CHECK(lab.sup.state() == FleetState::flying);
  for (int k = 0; k < 5; ++k) tick_ref(false);
  REQUIRE(lab.sup.state() == FleetState::holding);
  CHECK(lab.sup.hold_reason() == Reason::leader_lost);
  CHECK(lab.d(0).mode == DroneMode::hold);  // the leader holds too: its own pose is fine
  CHECK(lab.d(1).mode == DroneMode::hold);
  tick_ref(true);
  CHECK(lab.sup.state() == FleetState::flying);
  // Silent for the mocap loss's grace past the timeout: every drone lands.
  const double grace = lab.p.leader_land_timeout_s - lab.p.leader_hold_timeout_s;
  const int n = static_cast<int>((lab.p.reference_timeout_s + grace) / Lab::dt) - 3;
  for (int k = 0; k < n; ++k) tick_ref(false);
  CHECK(lab.sup.state() == FleetState::holding);
  for (int k = 0; k < 6; ++k) tick_ref(false);
  CHECK(lab.sup.state() == FleetState::landing);
  for (std::size_t i = 0; i < 3; ++i) CHECK(lab.d(i).mode == DroneMode::land);
  // No external reference (age < 0): the mocap rules alone.
  lab.sup.set_reference_age(-1.0);
}
