// Per-drone dynamics spread: the draws (ranges, determinism, independence of the fleet size), the
// World answering rc steps with each body's own gain, tau and delay, and the truth file.
#include <catch2/catch.hpp>

#include <unistd.h>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "skein/sim/sim_config.hpp"
#include "skein/sim/spread.hpp"
#include "skein/sim/world.hpp"

using skein::core::Vec3;
using skein::sim::Dynamics;
using skein::sim::DynamicsSpread;
using skein::sim::Motor;
using skein::sim::World;

namespace {

DynamicsSpread spread_on(std::uint64_t seed) {
  DynamicsSpread s;
  s.enabled = true;
  s.seed = seed;
  return s;
}

/// The rc-response fields a spread draws, for comparisons.
std::vector<double> response(const Dynamics& d) {
  return {d.full_stick_xy_mps,
          skein::sim::lateral_full_stick_mps(d),
          d.full_stick_z_mps,
          d.full_stick_yaw_rps,
          d.tau_xy_s,
          skein::sim::lateral_tau_s(d),
          d.tau_z_s,
          d.tau_yaw_s,
          d.delay_s};
}

void run(World& w, double& t, double dt, double seconds) {
  const auto n = static_cast<int>(std::lround(seconds / dt));
  for (int k = 0; k < n; ++k) {
    t += dt;
    w.step(dt, t);
  }
}

}  // namespace

TEST_CASE("spread draws lie in their ranges") {
  const Dynamics nom;
  DynamicsSpread s = spread_on(5);
  s.k_pct = 20;
  s.tau_min_s = 0.3;
  s.tau_max_s = 0.5;
  s.delay_min_s = 0.05;
  s.delay_max_s = 0.2;
  const double ratio = nom.tau_yaw_s / nom.tau_xy_s;
  for (std::size_t i = 0; i < 200; ++i) {
    const Dynamics d = skein::sim::drone_dynamics(nom, s, i);
    CAPTURE(i);
    CHECK(d.full_stick_xy_mps >= 0.8 * nom.full_stick_xy_mps);
    CHECK(d.full_stick_xy_mps <= 1.2 * nom.full_stick_xy_mps);
    CHECK(d.full_stick_lateral_mps >= 0.8 * nom.full_stick_xy_mps);
    CHECK(d.full_stick_lateral_mps <= 1.2 * nom.full_stick_xy_mps);
    CHECK(d.full_stick_z_mps >= 0.8 * nom.full_stick_z_mps);
    CHECK(d.full_stick_z_mps <= 1.2 * nom.full_stick_z_mps);
    CHECK(d.full_stick_yaw_rps >= 0.8 * nom.full_stick_yaw_rps);
    CHECK(d.full_stick_yaw_rps <= 1.2 * nom.full_stick_yaw_rps);
    for (double tau : {d.tau_xy_s, d.tau_lateral_s, d.tau_z_s}) {
      CHECK(tau >= 0.3);
      CHECK(tau <= 0.5);
    }
    CHECK(d.tau_yaw_s >= 0.3 * ratio - 1e-12);
    CHECK(d.tau_yaw_s <= 0.5 * ratio + 1e-12);
    CHECK(d.delay_s >= 0.05);
    CHECK(d.delay_s <= 0.2);
    // What the spread does not draw stays nominal.
    CHECK(d.max_acc_xy == nom.max_acc_xy);
    CHECK(d.takeoff_alt_m == nom.takeoff_alt_m);
  }
  SECTION("k_pct 0 and empty ranges give exactly the nominal gains and the range ends") {
    DynamicsSpread z = spread_on(5);
    z.k_pct = 0;
    z.tau_min_s = z.tau_max_s = 0.33;
    z.delay_min_s = z.delay_max_s = 0.07;
    const Dynamics d = skein::sim::drone_dynamics(nom, z, 3);
    CHECK(d.full_stick_xy_mps == nom.full_stick_xy_mps);
    CHECK(d.full_stick_lateral_mps == nom.full_stick_xy_mps);
    CHECK(d.full_stick_yaw_rps == nom.full_stick_yaw_rps);
    CHECK(d.tau_z_s == 0.33);
    CHECK(d.delay_s == 0.07);
  }
}

TEST_CASE("spread draws are deterministic, differ between drones and seeds, ignore fleet size") {
  const Dynamics nom;
  const auto a = skein::sim::fleet_dynamics(nom, spread_on(11), 3);
  const auto b = skein::sim::fleet_dynamics(nom, spread_on(11), 40);
  const auto c = skein::sim::fleet_dynamics(nom, spread_on(12), 3);
  REQUIRE(a.size() == 3);
  REQUIRE(b.size() == 40);
  for (std::size_t i = 0; i < 3; ++i) {
    CAPTURE(i);
    CHECK(response(a[i]) == response(skein::sim::drone_dynamics(nom, spread_on(11), i)));
    CHECK(response(a[i]) == response(b[i]));  // drone i's draw: the same in a fleet of 3 or 40
    const auto ra = response(a[i]), rc = response(c[i]);
    for (std::size_t f = 0; f < ra.size(); ++f) CHECK(ra[f] != rc[f]);  // another seed
  }
  for (std::size_t i = 0; i < b.size(); ++i)
    for (std::size_t j = i + 1; j < b.size(); ++j) {
      const auto ri = response(b[i]), rj = response(b[j]);
      for (std::size_t f = 0; f < ri.size(); ++f) CHECK(ri[f] != rj[f]);
    }
}

TEST_CASE("spread off: every drone has the nominal dynamics") {
  Dynamics nom;
  nom.full_stick_xy_mps = 1.7;
  nom.tau_z_s = 0.35;
  const DynamicsSpread off;
  CHECK(skein::sim::fleet_dynamics(nom, off, 5).empty());
  CHECK(response(skein::sim::drone_dynamics(nom, off, 4)) == response(nom));
  const World w(5, nom, {}, skein::sim::fleet_dynamics(nom, off, 5));
  for (std::size_t i = 0; i < 5; ++i) CHECK(response(w.dynamics(i)) == response(nom));
  CHECK_THROWS_AS(World(3, nom, {}, std::vector<Dynamics>(2, nom)), std::invalid_argument);
}

TEST_CASE("per-body dynamics equal to the shared ones fly bit-identically to the shared path") {
  const Dynamics nom;
  Dynamics lateral_set = nom;  // lateral given explicitly, equal to forward: the same code path
  lateral_set.full_stick_lateral_mps = nom.full_stick_xy_mps;
  lateral_set.tau_lateral_s = nom.tau_xy_s;
  World shared(2, nom, {Vec3(0, 0, 0), Vec3(2, 1, 0)});
  World own(2, nom, {Vec3(0, 0, 0), Vec3(2, 1, 0)}, {nom, lateral_set});
  double t = 0;
  const double dt = 0.005;
  for (World* w : {&shared, &own})
    for (std::size_t i = 0; i < 2; ++i) w->takeoff(i);
  for (int k = 1; k <= 2000; ++k) {
    t = k * dt;
    if (k % 23 == 0)
      for (World* w : {&shared, &own})
        for (std::size_t i = 0; i < 2; ++i)
          w->set_rc(
              i,
              {(k * 7) % 201 - 100, (k * 13 + 40) % 201 - 100, (k % 61) - 30, (k * 3) % 101 - 50},
              t);
    shared.step(dt, t);
    own.step(dt, t);
  }
  for (std::size_t i = 0; i < 2; ++i) {
    CAPTURE(i);
    REQUIRE(shared.body(i).motor == Motor::flying);
    CHECK(shared.body(i).pos == own.body(i).pos);
    CHECK(shared.body(i).vel == own.body(i).vel);
    CHECK(shared.body(i).yaw == own.body(i).yaw);
  }
}

TEST_CASE("a spread body answers an rc step on each axis with its own gain, tau and delay") {
  const Dynamics nom;
  const auto fleet = skein::sim::fleet_dynamics(nom, spread_on(7), 3);
  const std::size_t me = 2;
  const skein::core::DroneModel truth = skein::sim::axis_truth(fleet[me]);
  const double yaw0 = 0.7, dt = 0.001;
  const Vec3 fwd(std::cos(yaw0), std::sin(yaw0), 0), left(-std::sin(yaw0), std::cos(yaw0), 0);
  struct Case {
    skein::core::Axis axis;
    skein::sim::Rc rc;
  };
  // u = 20 rc units along each axis: x = rc b, y = -rc a, z = rc c, yaw = -rc d.
  const Case cases[] = {{skein::core::Axis::x, {0, 20, 0, 0}},
                        {skein::core::Axis::y, {-20, 0, 0, 0}},
                        {skein::core::Axis::z, {0, 0, 20, 0}},
                        {skein::core::Axis::yaw, {0, 0, 0, -20}}};
  for (const auto& c : cases) {
    const skein::core::AxisModel& m = truth.axis(c.axis);
    CAPTURE(skein::core::name_of(skein::core::kAxisNames, c.axis), m.k, m.tau_s, m.delay_s);
    World w(3, nom, {Vec3(0, 0, 0), Vec3(3, 0, 0), Vec3(-3, 0, 0)}, fleet);
    w.body(me).motor = Motor::flying;
    w.body(me).pos = Vec3(-3, 0, 1.0);
    w.body(me).yaw = yaw0;
    auto along = [&] {
      const skein::sim::Body& b = w.body(me);
      switch (c.axis) {
        case skein::core::Axis::x:
          return b.vel.dot(fwd);
        case skein::core::Axis::y:
          return b.vel.dot(left);
        case skein::core::Axis::z:
          return b.vel.z();
        case skein::core::Axis::yaw:
          break;
      }
      return b.yaw_rate;
    };
    double t = 0;
    w.set_rc(me, c.rc, t);
    while (t + dt < m.delay_s - 1e-6) {
      t += dt;
      w.step(dt, t);
    }
    CHECK(w.body(me).vel.norm() == 0.0);  // nothing before the delay
    CHECK(w.body(me).yaw_rate == 0.0);
    run(w, t, dt, m.delay_s + m.tau_s - t);
    const double v_ss = m.k * 20.0;
    CHECK(along() / v_ss == Approx(1.0 - std::exp(-1.0)).epsilon(0.01));
    run(w, t, dt, 10 * m.tau_s);
    CHECK(along() == Approx(v_ss).epsilon(1e-3));
    // Only the stepped axis moves.
    const skein::sim::Body& b = w.body(me);
    const double others = std::abs(b.vel.dot(fwd)) + std::abs(b.vel.dot(left)) +
                          std::abs(b.vel.z()) + std::abs(b.yaw_rate) - std::abs(along());
    CHECK(others < 1e-9);
  }
}

TEST_CASE("the truth: every drone with its drawn numbers, in axis-model units") {
  skein::config::Config lab;
  skein::sim::set_drone_count(lab, 4);
  const Dynamics nom;
  const DynamicsSpread s = spread_on(21);
  const World w(4, nom, {}, skein::sim::fleet_dynamics(nom, s, 4));
  const auto j = nlohmann::json::parse(skein::sim::truth_json(lab.drones, w, s));
  CHECK(j.at("spread") == true);
  CHECK(j.at("seed") == 21);
  REQUIRE(j.at("drones").size() == 4);
  for (std::size_t i = 0; i < 4; ++i) {
    const auto& d = j["drones"][i];
    const Dynamics dyn = skein::sim::drone_dynamics(nom, s, i);
    CAPTURE(i);
    CHECK(d.at("name") == lab.drones[i].name);
    CHECK(d.at("ip") == lab.drones[i].ip);
    CHECK(d.at("x").at("k").get<double>() == Approx(dyn.full_stick_xy_mps / 100.0));
    CHECK(d.at("x").at("tau_s").get<double>() == Approx(dyn.tau_xy_s));
    CHECK(d.at("y").at("k").get<double>() == Approx(dyn.full_stick_lateral_mps / 100.0));
    CHECK(d.at("y").at("tau_s").get<double>() == Approx(dyn.tau_lateral_s));
    CHECK(d.at("z").at("k").get<double>() == Approx(dyn.full_stick_z_mps / 100.0));
    CHECK(d.at("z").at("tau_s").get<double>() == Approx(dyn.tau_z_s));
    CHECK(d.at("yaw").at("k").get<double>() == Approx(dyn.full_stick_yaw_rps / 100.0));
    CHECK(d.at("yaw").at("tau_s").get<double>() == Approx(dyn.tau_yaw_s));
    for (const char* axis : {"x", "y", "z", "yaw"}) {
      CHECK(d.at(axis).at("delay_s").get<double>() == Approx(dyn.delay_s));
      CHECK(d.at(axis).at("k").get<double>() > 0.0);
    }
  }
  SECTION("spread off: the nominal model core::DroneModel documents") {
    const DynamicsSpread off;
    const World wn(4, nom);
    const auto jn = nlohmann::json::parse(skein::sim::truth_json(lab.drones, wn, off));
    CHECK(jn.at("spread") == false);
    const skein::core::DroneModel documented;
    for (const auto& d : jn.at("drones"))
      for (auto a : skein::core::kAllAxes) {
        const std::string name(skein::core::name_of(skein::core::kAxisNames, a));
        CHECK(d.at(name).at("k").get<double>() == Approx(documented.axis(a).k));
        CHECK(d.at(name).at("tau_s").get<double>() == Approx(documented.axis(a).tau_s));
        CHECK(d.at(name).at("delay_s").get<double>() == Approx(documented.axis(a).delay_s));
      }
  }
  SECTION("the file holds the same text; an unwritable path names itself") {
    const std::string path = "/tmp/skein_test_truth_" + std::to_string(::getpid()) + ".json";
    skein::sim::write_truth_file(path, lab.drones, w, s);
    std::ifstream in(path);
    std::stringstream text;
    text << in.rdbuf();
    CHECK(text.str() == skein::sim::truth_json(lab.drones, w, s));
    std::remove(path.c_str());
    CHECK_THROWS_WITH(skein::sim::write_truth_file("/nonexistent-dir/t.json", lab.drones, w, s),
                      Catch::Contains("/nonexistent-dir/t.json"));
  }
  SECTION("the log line names the drone and every axis") {
    const std::string line = skein::sim::truth_line("uav3", skein::sim::axis_truth(w.dynamics(2)));
    for (const char* part : {"uav3", " x k ", " y k ", " z k ", " yaw k ", "delay"})
      CHECK(line.find(part) != std::string::npos);
  }
}
