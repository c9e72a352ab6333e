// The remote leader's rules: its sample's age across daemons, its supervisor input, its
// extrapolation, the fleet following A, and the supervisor's leader-lost rule on a share that
// stops (hold, then land).
#include <catch2/catch.hpp>

#include <array>
#include <cmath>

#include "skein/core/enum_names.hpp"
#include "skein/core/remote_leader.hpp"

using namespace skein::core;

namespace {
constexpr std::int64_t kS = 1'000'000'000;

RemoteLeaderSample sample(double x, double y, double z, double rx_s, double age_s) {
  RemoteLeaderSample s;
  s.position[0] = x;
  s.position[1] = y;
  s.position[2] = z;
  s.yaw = 0.5;
  s.receive_ns = static_cast<std::int64_t>(rx_s * 1e9);
  s.age_at_send_ns = static_cast<std::int64_t>(age_s * 1e9);
  s.flight = FlightStatus::flying;
  s.leader_tracked = true;
  s.fleet = FleetState::flying;
  return s;
}

constexpr std::array<FleetState, 9> kStates = {
    FleetState::idle,    FleetState::taking_off, FleetState::forming,
    FleetState::flying,  FleetState::switching,  FleetState::holding,
    FleetState::landing, FleetState::landed,     FleetState::emergency};
}  // namespace

TEST_CASE("remote leader: the sample's capture time is its arrival minus its age when sent") {
  const RemoteLeaderSample s = sample(0, 0, 1, 100.0, 0.012);
  CHECK(remote_sample_time(s) == Approx(99.988));
  RemoteLeaderSample bad = s;
  bad.age_at_send_ns = -5 * kS;  // a negative age (a bad sender) is no age, never a future pose
  CHECK(remote_sample_time(bad) == Approx(100.0));
}

TEST_CASE("remote leader: as a supervisor input") {
  const DroneInput none = remote_leader_input(RemoteLeaderSample{});
  CHECK(none.link == LinkState::connecting);
  CHECK_FALSE(none.has_sample);
  CHECK(none.flight == FlightStatus::landed);

  RemoteLeaderSample s = sample(1, 2, 0.9, 50.0, 0.01);
  const DroneInput in = remote_leader_input(s);
  CHECK(in.link == LinkState::ok);
  CHECK(in.has_sample);
  CHECK(in.sample_valid);
  CHECK(in.sample_time_s == Approx(49.99));
  CHECK(in.position.isApprox(Vec3(1, 2, 0.9)));
  CHECK(yaw_of(in.orientation) == Approx(0.5));
  CHECK(in.flight == FlightStatus::flying);
  CHECK(in.binding.bound());
  CHECK_FALSE(in.tello.has);  // no telemetry to compare with

  s.flight = FlightStatus::landed;
  s.leader_tracked = false;
  const DroneInput down = remote_leader_input(s);
  CHECK(down.flight == FlightStatus::landed);
  CHECK_FALSE(down.has_sample);  // A has no fresh pose of its leader: nor has B
}

TEST_CASE("remote leader: extrapolated at its velocity and acceleration, within a bound") {
  RemoteLeaderSample s = sample(1, 0, 1, 10.0, 0.0);
  s.velocity[0] = 0.5;
  s.acceleration[1] = 2.0;
  const KinematicState a = remote_leader_state(s, 10.1);
  CHECK(a.position.x() == Approx(1.05));
  CHECK(a.position.y() == Approx(0.5 * 2.0 * 0.01));
  CHECK(a.velocity.y() == Approx(0.2));
  CHECK(a.yaw == Approx(0.5));
  const KinematicState before = remote_leader_state(s, 9.0);  // never backwards
  CHECK(before.position.isApprox(Vec3(1, 0, 1)));
  const KinematicState far = remote_leader_state(s, 20.0);  // a stale sample: at most 0.5 s
  CHECK(far.position.x() == Approx(1.0 + 0.5 * kMaxRemoteExtrapolation_s));
}

TEST_CASE("remote leader: B's fleet follows A's (every pair of states)") {
  for (const FleetState a : kStates)
    for (const FleetState b : kStates) {
      CAPTURE(to_string(a), to_string(b));
      const bool a_up = a == FleetState::taking_off || a == FleetState::forming ||
                        a == FleetState::flying || a == FleetState::switching;
      const bool a_down = a == FleetState::idle || a == FleetState::landing ||
                          a == FleetState::landed || a == FleetState::emergency;
      const bool b_ground = b == FleetState::idle || b == FleetState::landed;
      const bool b_up = !b_ground && b != FleetState::landing && b != FleetState::emergency;
      const FollowFleet want = a_up && b_ground ? FollowFleet::start
                               : a_down && b_up ? FollowFleet::land
                                                : FollowFleet::none;
      CHECK(follow_fleet(a, b, true) == want);
      CHECK(follow_fleet(a, b, false) == FollowFleet::none);  // stale: rule 5 decides
    }
  CHECK(follow_fleet(FleetState::holding, FleetState::flying, true) == FollowFleet::none);
  CHECK(follow_fleet(FleetState::landing, FleetState::holding, true) == FollowFleet::land);
}

TEST_CASE("remote leader: a share that stops is a lost leader: hold, then land") {
  SupervisorParams p;
  p.checks.staggered_takeoff = false;
  Supervisor sup(p, {"uav3", "uav1"}, 1);  // B: its follower, then the remote leader
  std::array<DroneInput, 2> in{};
  double t = 0.0;
  const double dt = 0.02;
  in[0].link = LinkState::ok;
  in[0].battery_pct = 90;
  in[0].sample_valid = true;
  in[0].position = Vec3(-0.8, 0.8, 0.0);
  in[0].binding.state = BindState::bound_by_name;
  RemoteLeaderSample s = sample(0, 0, 0, 0, 0.01);
  s.flight = FlightStatus::landed;
  bool share = true;
  const auto tick = [&] {
    t += dt;
    in[0].has_sample = true;
    in[0].sample_time_s = t;
    if (share) s.receive_ns = static_cast<std::int64_t>(t * 1e9);
    in[1] = remote_leader_input(s);
    sup.step(in, t);
  };
  tick();
  Command start;
  start.kind = CommandKind::start;
  char why[160] = {};
  REQUIRE(sup.check(start, why));
  sup.apply(start, t);
  in[0].flight = FlightStatus::flying;
  s.flight = FlightStatus::flying;
  for (int k = 0; k < 25; ++k) {
    in[0].position.z() += 1.0 / 25;
    s.position[2] += 1.0 / 25;
    tick();
  }
  for (int k = 0; k < 300 && sup.state() != FleetState::flying; ++k) tick();
  REQUIRE(sup.state() == FleetState::flying);
  CHECK(sup.drone(0).mode == DroneMode::form);

  share = false;  // A killed or the link cut: no more samples
  const double cut = t;
  while (sup.state() == FleetState::flying && t - cut < 5) tick();
  CHECK(sup.state() == FleetState::holding);
  CHECK(sup.hold_reason() == Reason::leader_lost);
  CHECK(t - cut == Approx(p.leader_hold_timeout_s).margin(0.05));
  CHECK(sup.drone(0).mode == DroneMode::hold);
  while (sup.state() == FleetState::holding && t - cut < 5) tick();
  CHECK(sup.state() == FleetState::landing);
  CHECK(t - cut == Approx(p.leader_land_timeout_s).margin(0.05));
  CHECK(sup.drone(0).mode == DroneMode::land);
}

TEST_CASE(
    "remote leader: how B's start joins A's flight (every A state x B state x leader flight)") {
  constexpr std::array kFlights = {FlightStatus::landed, FlightStatus::taking_off,
                                   FlightStatus::flying, FlightStatus::landing};
  for (const FleetState a : kStates)
    for (const FleetState b : kStates)
      for (const FlightStatus l : kFlights)
        for (const bool fresh : {true, false}) {
          CAPTURE(to_string(a), to_string(b), to_string(l), fresh);
          const bool a_up = a == FleetState::taking_off || a == FleetState::forming ||
                            a == FleetState::flying || a == FleetState::switching;
          const bool b_ground = b == FleetState::idle || b == FleetState::landed;
          const FollowStart want = !(fresh && a_up && b_ground) ? FollowStart::none
                                   : l == FlightStatus::landed  ? FollowStart::with_takeoff
                                   : l == FlightStatus::landing ? FollowStart::none
                                                                : FollowStart::in_flight;
          CHECK(follow_start(a, l, b, fresh) == want);
          // A start only where follow_fleet starts.
          if (want != FollowStart::none) CHECK(follow_fleet(a, b, fresh) == FollowFleet::start);
        }
  // B started late, A flying its leader: joined in flight.
  CHECK(follow_start(FleetState::flying, FlightStatus::flying, FleetState::idle, true) ==
        FollowStart::in_flight);
  // A holding (its leader lost on A's side): nothing to join.
  CHECK(follow_start(FleetState::holding, FlightStatus::flying, FleetState::idle, true) ==
        FollowStart::none);
}

// B's staggered takeoff with A's leader already in the air: the leader's body cannot rise from
// where it is, so the identity check (the launched drone's body must rise) fails after
// identity_timeout_s and lands B; with leader_already_up() the leader counts as up and B's own
// drone is launched at once, rises, and the fleet forms.
TEST_CASE("remote leader: a late join - the leader already up passes B's staggered takeoff") {
  for (const bool mark : {false, true}) {
    CAPTURE(mark);
    SupervisorParams p;  // staggered takeoff with its identity check (the default)
    REQUIRE(p.checks.staggered_takeoff);
    Supervisor sup(p, {"uav3", "uav1"}, 1);  // B: its follower, then the remote leader
    std::array<DroneInput, 2> in{};
    double t = 0.0;
    const double dt = 0.02;
    in[0].link = LinkState::ok;
    in[0].battery_pct = 90;
    in[0].sample_valid = true;
    in[0].position = Vec3(-0.8, 0.8, 0.0);
    in[0].binding.state = BindState::bound_by_name;
    RemoteLeaderSample s = sample(0, 0, 1.0, 0, 0.01);  // A's leader flying at 1 m
    bool b_ground = true;
    const auto tick = [&] {
      t += dt;
      in[0].has_sample = true;
      in[0].sample_time_s = t;
      s.receive_ns = static_cast<std::int64_t>(t * 1e9);
      in[1] = remote_leader_input(s);
      if (b_ground) in[1].flight = FlightStatus::landed;  // ControlStep's rule before a start
      sup.step(in, t);
    };
    tick();
    Command start;
    start.kind = CommandKind::start;
    char why[160] = {};
    REQUIRE(sup.check(start, why));
    sup.apply(start, t);
    b_ground = false;
    if (mark) {
      CHECK(sup.leader_already_up(t));
      CHECK_FALSE(sup.leader_already_up(t));  // once only
    }
    CHECK(sup.launched() == (mark ? 2U : 1U));  // marked: B's own drone launched at once
    // B's drone takes off where it stands when (and only when) it is launched.
    for (int k = 0; k < 400 && sup.state() == FleetState::taking_off; ++k) {
      if (sup.drone(0).mode == DroneMode::takeoff && in[0].position.z() < 1.0) {
        in[0].flight = FlightStatus::taking_off;
        in[0].position.z() += 1.0 / 25;
        if (in[0].position.z() >= 1.0) in[0].flight = FlightStatus::flying;
      }
      tick();
    }
    if (mark) {
      CHECK(sup.state() == FleetState::forming);
      CHECK(in[0].position.z() >= 1.0);
      CHECK(std::string(sup.note(1)).empty());
    } else {  // the old behaviour: the identity check fails on the leader, B lands
      CHECK(sup.state() == FleetState::landing);
      CHECK(in[0].position.z() == 0.0);
      CHECK(std::string(sup.note(1)).find("no body rose") != std::string::npos);
    }
  }
}

TEST_CASE("remote leader: no rejoin after a lost leader (every latch x A state x B state)") {
  constexpr std::array kReasons = {Reason::none, Reason::leader_lost, Reason::operator_land};
  for (const bool latched : {false, true})
    for (const FleetState a : kStates)
      for (const bool fresh : {true, false})
        for (const FleetState b : kStates)
          for (const Reason r : kReasons) {
            CAPTURE(latched, to_string(a), fresh, to_string(b), to_string(r));
            const bool a_down = a == FleetState::idle || a == FleetState::landing ||
                                a == FleetState::landed || a == FleetState::emergency;
            const bool b_on =
                b == FleetState::forming || b == FleetState::flying || b == FleetState::switching;
            const bool want = b == FleetState::holding && r == Reason::leader_lost ? true
                              : b_on                                               ? false
                              : fresh && a_down                                    ? false
                                                                                   : latched;
            CHECK(rejoin_latch(latched, a, fresh, b, r) == want);
          }
  // Landed for a lost leader, A still flying: the latch holds; A lands: cleared.
  CHECK(rejoin_latch(true, FleetState::flying, true, FleetState::landed, Reason::none));
  CHECK(rejoin_latch(true, FleetState::flying, true, FleetState::idle, Reason::none));
  CHECK_FALSE(rejoin_latch(true, FleetState::landed, true, FleetState::idle, Reason::none));
  // An operator hold is no lost leader.
  CHECK_FALSE(rejoin_latch(false, FleetState::flying, true, FleetState::holding, Reason::none));
}
