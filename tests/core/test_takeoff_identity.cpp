// Staggered takeoff with its identity check, and the in-flight mocap-vs-telemetry check, in the
// supervisor (core/supervisor_checks.cpp) and core::TelemetryCheck, on a fake clock.
#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <cstring>
#include <string>

#include "skein/core/supervisor.hpp"

using namespace skein::core;

namespace {

bool has(const char* text, const char* part) {
  return std::strstr(text, part) != nullptr;
}

// Three drones on the floor (z = 0); each tick samples every pose and sends each drone's Tello
// state from its TRUE height (`truth`), which the mocap poses follow unless a test swaps them.
struct Lab {
  SupervisorParams p;
  Supervisor sup;
  std::array<DroneInput, 3> in{};
  std::array<double, 3> truth{0, 0, 0};
  double t = 0.0;
  static constexpr double dt = 0.02;

  explicit Lab(std::size_t leader = 0, SupervisorParams params = {})
      : p(params), sup(p, {"uav1", "uav2", "uav3"}, leader) {
    for (std::size_t i = 0; i < 3; ++i) {
      in[i].link = LinkState::ok;
      in[i].battery_pct = 90;
      in[i].sample_valid = true;
      in[i].position = Vec3(0.0, -1.0 + static_cast<double>(i), 0.0);
      in[i].binding.state = BindState::bound_by_name;
    }
    tick();
  }
  void tick() {
    t += dt;
    for (std::size_t i = 0; i < 3; ++i) {
      in[i].has_sample = true;
      in[i].sample_time_s = t;
      in[i].tello.has = true;
      in[i].tello.time_s = t;
      in[i].tello.tof_cm = std::max(10, static_cast<int>(std::lround(truth[i] * 100)));
    }
    sup.step(in, t);
  }
  void run(double seconds) {
    for (int k = 0; k < static_cast<int>(seconds / dt + 0.5); ++k) tick();
  }
  bool command(CommandKind k, int drone = -1) {
    Command c;
    c.kind = k;
    c.drone = drone;
    char why[160] = {};
    if (!sup.check(c, why)) return false;
    sup.apply(c, t);
    return true;
  }
  const DroneStatus& d(std::size_t i) const { return sup.drone(i); }
  // Body `body` climbs by `dz` over `s` seconds (plausible poses), the Tello `drone` with it.
  void climb(std::size_t body, double dz, double s = 0.5) {
    const int n = static_cast<int>(s / dt + 0.5);
    for (int k = 0; k < n; ++k) {
      in[body].position.z() += dz / n;
      truth[body] = in[body].position.z();
      tick();
    }
  }
  bool saw_alert(Reason r) const {
    for (const auto& e : sup.events())
      if (e.kind == SupervisorEvent::Kind::alert && e.reason == r) return true;
    return false;
  }
};

}  // namespace

TEST_CASE("staggered takeoff: one at a time, the leader first, each once its body rose") {
  Lab lab(1);  // leader uav2: order uav2, uav1, uav3
  REQUIRE(lab.command(CommandKind::start));
  lab.tick();
  CHECK(lab.d(1).mode == DroneMode::takeoff);
  CHECK(lab.d(1).action == Action::takeoff);
  CHECK(lab.d(0).mode == DroneMode::off);
  CHECK(lab.d(0).action == Action::none);
  CHECK(lab.d(2).action == Action::none);
  lab.in[1].flight = FlightStatus::taking_off;
  lab.climb(1, 0.25);  // below takeoff_rise_m: the next waits
  CHECK(lab.d(0).action == Action::none);
  CHECK(lab.sup.launched() == 1);
  lab.climb(1, 0.1);  // 0.35 m: risen
  CHECK(lab.sup.launched() == 2);
  CHECK(lab.d(0).mode == DroneMode::takeoff);
  CHECK(lab.d(0).action == Action::takeoff);
  CHECK(lab.d(2).action == Action::none);
  lab.in[0].flight = FlightStatus::taking_off;
  lab.climb(0, 0.4);
  CHECK(lab.d(2).action == Action::takeoff);
  lab.in[2].flight = FlightStatus::taking_off;
  lab.climb(2, 0.4);
  for (auto& x : lab.in) x.flight = FlightStatus::flying;
  lab.tick();
  CHECK(lab.sup.state() == FleetState::forming);
  for (std::size_t i = 0; i < 3; ++i) {
    CHECK(lab.d(i).suspect == -1);
    CHECK(std::string(lab.sup.note(i)).empty());
  }
}

TEST_CASE("staggered takeoff: off in the config takes off every drone at once") {
  SupervisorParams p;
  p.checks.staggered_takeoff = false;
  Lab lab(0, p);
  REQUIRE(lab.command(CommandKind::start));
  lab.tick();
  for (std::size_t i = 0; i < 3; ++i) CHECK(lab.d(i).action == Action::takeoff);
}

TEST_CASE(
    "identity: the launched drone's takeoff raised another's body -> it lands, flight refused") {
  Lab lab;
  REQUIRE(lab.command(CommandKind::start));
  lab.tick();
  lab.in[0].flight = FlightStatus::taking_off;  // uav1's takeoff went to uav2's address...
  lab.sup.clear_events();
  bool alert = false;
  for (int k = 0; k < 25 && lab.sup.state() == FleetState::taking_off; ++k) {
    lab.in[1].position.z() += 0.02;  // ...so uav2's body rises
    lab.tick();
    alert = alert || lab.saw_alert(Reason::identity);
  }
  REQUIRE(lab.sup.state() == FleetState::landing);
  CHECK(alert);
  CHECK(lab.d(0).reason == Reason::identity);
  CHECK(lab.d(0).mode == DroneMode::land);
  CHECK(lab.d(0).action == Action::land);
  CHECK(lab.d(0).suspect == 1);
  CHECK(lab.d(0).retired);
  CHECK(has(lab.sup.note(0), "uav1's takeoff raised uav2's body"));
  CHECK(has(lab.sup.note(0), "swapped addresses or rigid bodies"));
  CHECK(lab.d(1).action == Action::none);  // never launched
  CHECK(lab.d(2).action == Action::none);
  lab.in[0].flight = FlightStatus::landed;
  lab.tick();
  CHECK(lab.sup.state() == FleetState::landed);
}

TEST_CASE("identity: a later drone's swap lands it and every airborne drone") {
  Lab lab;
  REQUIRE(lab.command(CommandKind::start));
  lab.tick();
  lab.in[0].flight = FlightStatus::taking_off;
  lab.climb(0, 0.4);  // uav1 verified; uav2 launched
  REQUIRE(lab.d(1).action == Action::takeoff);
  lab.in[1].flight = FlightStatus::taking_off;
  lab.climb(2, 0.4);  // but uav3's body rises
  REQUIRE(lab.sup.state() == FleetState::landing);
  CHECK(lab.d(1).reason == Reason::identity);
  CHECK(lab.d(1).suspect == 2);
  CHECK(has(lab.sup.note(1), "uav2's takeoff raised uav3's body"));
  CHECK(lab.d(0).mode == DroneMode::land);  // the verified leader lands too (the fleet)
  CHECK(lab.d(0).reason == Reason::fleet);
  CHECK(std::string(lab.sup.note(0)).empty());
  CHECK(lab.d(2).action == Action::none);
}

TEST_CASE("identity: airborne by telemetry, no body rose within the timeout") {
  Lab lab;
  REQUIRE(lab.command(CommandKind::start));
  lab.tick();
  lab.in[0].flight = FlightStatus::taking_off;
  lab.truth[0] = 0.6;  // the Tello's tof says up; its body (bound to something else) stays
  lab.run(lab.p.checks.identity_timeout_s - 0.2);
  CHECK(lab.sup.state() == FleetState::taking_off);
  lab.run(0.4);
  REQUIRE(lab.sup.state() == FleetState::landing);
  CHECK(lab.d(0).reason == Reason::identity);
  CHECK(lab.d(0).suspect == -1);
  CHECK(has(lab.sup.note(0), "no body rose"));
}

TEST_CASE("identity: no body and no telemetry rise is not an identity failure (takeoff waits)") {
  Lab lab;
  REQUIRE(lab.command(CommandKind::start));
  lab.tick();
  lab.in[0].flight = FlightStatus::taking_off;  // requested; nothing rises, tof stays at 10
  lab.run(lab.p.checks.identity_timeout_s + 1.0);
  CHECK(lab.sup.state() == FleetState::taking_off);
  CHECK(lab.d(0).reason != Reason::identity);
  lab.run(lab.p.takeoff_timeout_s);  // the takeoff timeout ends it
  CHECK(lab.sup.state() == FleetState::landing);
  CHECK(lab.d(0).reason == Reason::takeoff_failed);
}

namespace {
// A flight of the Lab's three drones at 1 m, each Tello's state from its true motion.
void fly(Lab& lab) {
  REQUIRE(lab.command(CommandKind::start));
  lab.tick();
  for (std::size_t i = 0; i < 3; ++i) {
    lab.in[i].flight = FlightStatus::taking_off;
    lab.climb(i, 1.0, 1.0);
  }
  for (auto& x : lab.in) x.flight = FlightStatus::flying;
  lab.tick();
  REQUIRE(lab.sup.state() == FleetState::forming);
  lab.run(lab.p.form_up_s + 0.1);
  REQUIRE(lab.sup.state() == FleetState::flying);
}
}  // namespace

TEST_CASE("telemetry: a body swap in flight makes both drones hover, latched, saying why") {
  Lab lab;
  fly(lab);
  lab.run(3.0);
  for (std::size_t i = 0; i < 3; ++i) CHECK(lab.d(i).reason != Reason::telemetry_mismatch);
  // uav2 flies at 1.0 m, uav3 at 1.6 m; the mocap then swaps their bodies.
  lab.in[2].position.z() = 1.6;
  lab.truth[2] = 1.6;
  lab.run(1.0);
  REQUIRE(lab.d(2).mode == DroneMode::form);
  std::swap(lab.in[1].position, lab.in[2].position);
  lab.run(0.5);
  CHECK(lab.d(1).mode != DroneMode::hover);  // not yet: the window is 1 s
  lab.run(1.0);
  CHECK(lab.d(1).mode == DroneMode::hover);
  CHECK(lab.d(1).reason == Reason::telemetry_mismatch);
  CHECK(lab.d(2).mode == DroneMode::hover);
  CHECK(lab.d(1).mismatch.quantity == CheckQuantity::height);
  CHECK(lab.d(1).mismatch.mocap == Approx(1.6).margin(0.01));
  CHECK(lab.d(1).mismatch.telemetry == Approx(1.0).margin(0.01));
  CHECK(has(lab.sup.note(1), "uav2 telemetry mismatch: height mocap 1.60 m, tof 1.00 m"));
  CHECK(lab.d(0).mode == DroneMode::track);           // the leader is fine
  std::swap(lab.in[1].position, lab.in[2].position);  // the swap undone: still latched
  lab.run(2.0);
  CHECK(lab.d(1).mode == DroneMode::hover);
  REQUIRE(lab.command(CommandKind::land, 1));  // the operator lands it
  lab.tick();
  CHECK(lab.d(1).mode == DroneMode::land);
  REQUIRE(lab.command(CommandKind::stop));
  lab.tick();
  CHECK(lab.d(2).mode == DroneMode::land);
}

TEST_CASE("telemetry: off in the config, no check") {
  SupervisorParams p;
  p.checks.telemetry_check = false;
  Lab lab(0, p);
  fly(lab);
  lab.truth[1] = 2.0;  // the tof disagrees by 1 m
  lab.run(3.0);
  CHECK(lab.d(1).mode == DroneMode::form);
}

// ---- TelemetryCheck alone --------------------------------------------------------------------

namespace {
struct Probe {
  FlightCheckParams p;
  TelemetryCheck c;
  TelloState tel;
  double t = 0.0;
  Mismatch m;
  int fired = 0;
  Probe() {
    c.reset(0.0);
    tel.has = true;
  }
  // `s` seconds of a drone at `pos` moving at `vel` (world), mocap yaw rate `wm` from yaw `y0`;
  // the Tello says tof `tof_m`, body velocity (vgx, vgy) and its own yaw rate `wt` (rad/s CCW),
  // state at 10 Hz in whole degrees.
  void run(double s, Vec3 pos, Vec3 vel, double y0, double wm, double tof_m, int vgx, int vgy,
           double wt) {
    const double t0 = t;
    for (int k = 0; k < static_cast<int>(s / 0.02 + 0.5); ++k) {
      t += 0.02;
      const double el = t - t0;
      if (std::fmod(el + 1e-9, 0.1) < 0.02) {
        tel.time_s = t;
        tel.tof_cm = static_cast<int>(std::lround(tof_m * 100));
        tel.vgx = vgx;
        tel.vgy = vgy;
        tel.yaw_deg = static_cast<int>(std::lround(-(y0 + wt * el) * 180.0 / 3.14159265358979));
      }
      const Vec3 at = pos + vel * el;
      if (c.step(p, tel, at, vel, wrap_angle(y0 + wm * el), t, m)) ++fired;
    }
  }
};
}  // namespace

TEST_CASE("telemetry check: agreeing telemetry (quantised, 10 Hz) never fires") {
  Probe pr;
  // Hover; then forward at 0.5 m/s facing +y (vgx 5 dm/s); then right (world +x) at 0.4 m/s
  // (vgy +4); then turning at 1 rad/s both ways.
  pr.run(3.0, Vec3(0, 0, 1.0), Vec3::Zero(), 0.3, 0.0, 1.0, 0, 0, 0.0);
  pr.run(3.0, Vec3(0, 0, 1.0), Vec3(0, 0.5, 0), std::acos(-1.0) / 2, 0.0, 1.0, 5, 0, 0.0);
  pr.run(3.0, Vec3(0, 0, 1.0), Vec3(0.4, 0, 0), std::acos(-1.0) / 2, 0.0, 1.0, 0, 4, 0.0);
  pr.run(3.0, Vec3(0, 0, 1.0), Vec3::Zero(), 0.0, 1.0, 1.0, 0, 0, 1.0);
  pr.run(3.0, Vec3(0, 0, 1.2), Vec3::Zero(), 0.0, -1.0, 1.19, 0, 0, -1.0);
  CHECK(pr.fired == 0);
}

TEST_CASE("telemetry check: each quantity's sustained disagreement fires, naming it") {
  SECTION("height") {
    Probe pr;
    pr.run(0.9, Vec3(0, 0, 1.5), Vec3::Zero(), 0, 0, 1.0, 0, 0, 0);
    CHECK(pr.fired == 0);
    pr.run(0.2, Vec3(0, 0, 1.5), Vec3::Zero(), 0, 0, 1.0, 0, 0, 0);
    CHECK(pr.fired > 0);
    CHECK(pr.m.quantity == CheckQuantity::height);
    CHECK(pr.m.mocap == Approx(1.5));
    CHECK(pr.m.telemetry == Approx(1.0));
  }
  SECTION("velocity: the Tello says hover, the body moves at 1 m/s") {
    Probe pr;
    pr.run(1.5, Vec3(0, 0, 1), Vec3(1.0, 0, 0), 0, 0, 1.0, 0, 0, 0);
    CHECK(pr.fired > 0);
    CHECK(pr.m.quantity == CheckQuantity::velocity);
    CHECK(pr.m.mocap == Approx(1.0));
    CHECK(pr.m.telemetry == Approx(0.0));
  }
  SECTION("velocity: vgy's sign (right positive) matters") {
    Probe pr;
    pr.run(1.5, Vec3(0, 0, 1), Vec3(0, 0.4, 0), 0, 0, 1.0, 0, 4, 0);  // moving LEFT, vgy +4
    CHECK(pr.fired > 0);
    CHECK(pr.m.quantity == CheckQuantity::velocity);
  }
  SECTION("yaw rate: the body turns, the Tello does not") {
    Probe pr;
    pr.run(2.0, Vec3(0, 0, 1), Vec3::Zero(), 0, 1.0, 1.0, 0, 0, 0.0);
    CHECK(pr.fired > 0);
    CHECK(pr.m.quantity == CheckQuantity::yaw_rate);
    CHECK(pr.m.mocap == Approx(1.0).margin(0.05));
    CHECK(pr.m.telemetry == Approx(0.0).margin(0.05));
  }
}

TEST_CASE("telemetry check: short disagreements restart the window, stale telemetry pauses") {
  Probe pr;
  for (int k = 0; k < 5; ++k) {
    pr.run(0.6, Vec3(0, 0, 1.5), Vec3::Zero(), 0, 0, 1.0, 0, 0, 0);  // 0.6 s off
    pr.run(0.4, Vec3(0, 0, 1.0), Vec3::Zero(), 0, 0, 1.0, 0, 0, 0);  // then right
  }
  CHECK(pr.fired == 0);
  // The state stream stops: however long the mocap disagrees with the last one, no mismatch.
  Probe st;
  st.run(0.2, Vec3(0, 0, 1.0), Vec3::Zero(), 0, 0, 1.0, 0, 0, 0);
  for (int k = 0; k < 100; ++k) {
    st.t += 0.02;
    if (st.c.step(st.p, st.tel, Vec3(0, 0, 2.0), Vec3::Zero(), 0.0, st.t, st.m)) ++st.fired;
  }
  CHECK(st.fired == 0);
}
