// daemon/ident_flight.hpp, the identification flight's loop side: the stick on each axis's rc
// channel, the PID state it clears, what record() measures, begin()'s refusals and the hand-off
// to the sink; and a whole flight on simulated FOPDT plants whose fit recovers the plants.
#include <catch2/catch.hpp>

#include <cmath>
#include <string>
#include <vector>

#include "ident_plant.hpp"
#include "skein/daemon/ident_worker.hpp"

using namespace skein;
using core::Axis;
using daemon::IdentFlight;
using daemon::IdentRecord;

namespace {

struct RecordingSink final : daemon::IdentSink {
  int calls = 0;
  bool busy_at_submit = false;
  IdentRecord* record = nullptr;
  void submit(IdentRecord& r) noexcept override {
    ++calls;
    busy_at_submit = r.busy.load();
    record = &r;
  }
};

core::PidState used_pid() {
  core::PidState s;
  s.integral = 1.5;
  s.prev_error = 0.25;
  s.derivative = -0.5;
  return s;
}

bool cleared(const core::PidState& s) {
  return s.integral == 0.0 && s.prev_error == 0.0 && s.derivative == 0.0;
}

core::DroneStatus at(const core::Vec3& p, double yaw, double age = 0.0) {
  core::DroneStatus st;
  st.position = p;
  st.yaw = yaw;
  st.mocap_age_s = age;
  return st;
}

// p + R(yaw) (fwd, left, up)
core::Vec3 body_offset(const core::Vec3& p, double yaw, double fwd, double left, double up) {
  return p + core::Vec3(std::cos(yaw) * fwd - std::sin(yaw) * left,
                        std::sin(yaw) * fwd + std::cos(yaw) * left, up);
}

}  // namespace

TEST_CASE("ident flight: override drives the axis's rc channel with its sign, clears its PID") {
  const core::IdentParams q;
  for (std::size_t k = 0; k < 4; ++k) {
    const Axis axis = core::kAllAxes[k];
    INFO("axis " << core::name_of(core::kAxisNames, axis));
    const core::IdentPlan plan = core::make_ident_plan(1u << 1, std::uint8_t(1u << k), q);
    IdentFlight f;
    const char* why = "";
    REQUIRE(f.begin(plan, 10.0, &why));
    const int stick = core::to_rc(q.amplitude(axis));
    REQUIRE(stick != 0);
    for (const int sign : {+1, -1}) {
      const double t_in = q.lead_s + (sign > 0 ? 0.5 : 1.5) * q.step_s;
      REQUIRE_FALSE(f.advance(10.0 + t_in, nullptr));
      CHECK(f.testing(1));
      CHECK_FALSE(f.testing(0));
      tello::RcCommand rc;
      rc.a = rc.b = rc.c = rc.d = 7;
      core::LawState law{used_pid(), used_pid(), used_pid(), used_pid()};
      f.override(rc, law);
      const int u = sign * stick;
      // u_x = rc b, u_y = -rc a, u_z = rc c, u_yaw = -rc d; the other channels stay the law's
      CHECK(rc.b == (axis == Axis::x ? u : 7));
      CHECK(rc.a == (axis == Axis::y ? -u : 7));
      CHECK(rc.c == (axis == Axis::z ? u : 7));
      CHECK(rc.d == (axis == Axis::yaw ? -u : 7));
      CHECK(cleared(law.x) == (axis == Axis::x));
      CHECK(cleared(law.y) == (axis == Axis::y));
      CHECK(cleared(law.z) == (axis == Axis::z));
      CHECK(cleared(law.yaw) == (axis == Axis::yaw));
    }
    // the hold phases leave the law's rc and state alone
    for (const double t_in : {0.5 * q.lead_s, q.lead_s + 2.0 * q.step_s + 0.5 * q.settle_s}) {
      REQUIRE_FALSE(f.advance(10.0 + t_in, nullptr));
      tello::RcCommand rc;
      rc.a = rc.b = rc.c = rc.d = 7;
      core::LawState law{used_pid(), used_pid(), used_pid(), used_pid()};
      f.override(rc, law);
      CHECK((rc.a == 7 && rc.b == 7 && rc.c == 7 && rc.d == 7));
      CHECK_FALSE((cleared(law.x) || cleared(law.y) || cleared(law.z) || cleared(law.yaw)));
    }
  }
}

TEST_CASE("ident flight: record measures along the start yaw's body axes, unwraps yaw") {
  const core::IdentParams q;
  const double seg = q.segment_s();
  const core::IdentPlan plan = core::make_ident_plan(1u, 0x0f, q);  // x, y, z, yaw of drone 0
  IdentFlight f;
  RecordingSink sink;
  const char* why = "";
  REQUIRE(f.begin(plan, 0.0, &why));
  tello::RcCommand rc;
  rc.a = -12;
  rc.b = 11;
  rc.c = 13;
  rc.d = -14;
  const double yaw0 = 0.8;

  // x: the start pose is the segment's hold target; then forward 0.3, left -0.2, up 0.05
  const core::Vec3 p0(1.0, 2.0, 1.0);
  f.advance(0.0, &sink);
  const core::Target t0 = f.target(at(p0, yaw0), nullptr);
  CHECK((t0.position - p0).norm() == 0.0);
  CHECK(t0.yaw == yaw0);
  f.record(at(p0, yaw0), 0.0, rc);
  f.advance(0.1, &sink);
  const core::DroneStatus moved = at(body_offset(p0, yaw0, 0.3, -0.2, 0.05), yaw0, 0.03);
  CHECK((f.target(moved, nullptr).position - p0).norm() == 0.0);  // the target stays the start
  f.record(moved, 0.1, rc);

  // y: a new segment captures a new start pose
  const core::Vec3 p1(2.0, 0.0, 1.5);
  f.advance(seg + 0.01, &sink);
  CHECK((f.target(at(p1, yaw0), nullptr).position - p1).norm() == 0.0);
  f.record(at(p1, yaw0), seg, rc);
  f.record(at(body_offset(p1, yaw0, 0.3, -0.2, 0.0), yaw0), seg + 0.02, rc);

  // z: the height
  const core::Vec3 p2(2.0, 0.0, 1.2);
  f.advance(2 * seg + 0.01, &sink);
  f.target(at(p2, yaw0), nullptr);
  f.record(at(p2 + core::Vec3(0.1, 0.1, 0.3), yaw0), 2 * seg, rc);

  // yaw: from 3.0 rad counter-clockwise across +pi
  const double yaw3 = 3.0;
  f.advance(3 * seg + 0.01, &sink);
  f.target(at(p2, yaw3), nullptr);
  const int n_yaw = 12;
  for (int k = 0; k < n_yaw; ++k)
    f.record(at(p2, core::wrap_angle(yaw3 + 0.05 * k)), 3 * seg + 0.02 * k, rc);

  REQUIRE(f.advance(4 * seg + 0.01, &sink));
  REQUIRE(sink.calls == 1);
  const IdentRecord& r = *sink.record;
  REQUIRE(r.count[0] == 2);
  CHECK(r.segment(0)[0].p == Approx(0.0).margin(1e-12));
  CHECK(r.segment(0)[1].p == Approx(0.3));
  CHECK(r.segment(0)[1].u == rc.b);
  CHECK(r.segment(0)[1].t_cmd == 0.1);
  CHECK(r.segment(0)[1].t_meas == Approx(0.07));
  REQUIRE(r.count[1] == 2);
  CHECK(r.segment(1)[0].p == Approx(0.0).margin(1e-12));
  CHECK(r.segment(1)[1].p == Approx(-0.2));
  CHECK(r.segment(1)[1].u == -rc.a);
  REQUIRE(r.count[2] == 1);
  CHECK(r.segment(2)[0].p == Approx(p2.z() + 0.3));
  CHECK(r.segment(2)[0].u == rc.c);
  REQUIRE(r.count[3] == static_cast<std::size_t>(n_yaw));
  CHECK(core::wrap_angle(yaw3 + 0.05 * (n_yaw - 1)) < 0.0);  // it did cross +pi
  for (int k = 0; k < n_yaw; ++k) {
    CHECK(r.segment(3)[k].p == Approx(0.05 * k).margin(1e-9));
    CHECK(r.segment(3)[k].u == -rc.d);
  }
}

TEST_CASE("ident flight: begin refuses while flying, while fitting, and an empty plan") {
  const core::IdentPlan plan = core::make_ident_plan(1u, 0b0001u);
  IdentFlight f;
  const char* why = "";
  CHECK_FALSE(f.begin(core::make_ident_plan(0u, 0x0f), 0.0, &why));
  CHECK(std::string(why).find("nothing") != std::string::npos);
  CHECK_FALSE(f.flying());
  REQUIRE(f.begin(plan, 0.0, &why));
  CHECK(f.flying());
  why = "";
  CHECK_FALSE(f.begin(plan, 1.0, &why));
  CHECK(std::string(why).find("running") != std::string::npos);

  RecordingSink sink;
  CHECK_FALSE(f.advance(plan.duration_s() - 0.01, &sink));
  CHECK(sink.calls == 0);
  CHECK(f.advance(plan.duration_s(), &sink));
  CHECK_FALSE(f.flying());
  REQUIRE(sink.calls == 1);
  CHECK(sink.busy_at_submit);
  CHECK(f.fitting());
  CHECK_FALSE(f.advance(plan.duration_s() + 1.0, &sink));  // handed over once
  CHECK(sink.calls == 1);
  why = "";
  CHECK_FALSE(f.begin(plan, 20.0, &why));
  CHECK(std::string(why).find("fitted") != std::string::npos);
  sink.record->busy.store(false);  // the worker is done with it
  CHECK_FALSE(f.fitting());
  CHECK(f.begin(plan, 20.0, &why));

  // abort: nothing is handed over
  f.abort();
  CHECK_FALSE(f.flying());
  CHECK_FALSE(f.advance(20.0 + plan.duration_s(), &sink));
  CHECK(sink.calls == 1);

  // no sink: the record is free again at once
  REQUIRE(f.begin(plan, 30.0, &why));
  CHECK(f.advance(30.0 + plan.duration_s() + 0.01, nullptr));
  CHECK_FALSE(f.fitting());
}

TEST_CASE("ident flight: a whole flight on FOPDT plants, the fit recovers k, k_neg, tau and d") {
  std::vector<test::FopdtDrone> drones(2);
  // drone 0: asymmetric x, other numbers than the nominal model; delays off the 20 ms tick
  drones[0].model.x = {0.016, 0.012, 0.45, 0.13};
  drones[0].model.y = {0.018, 0.0, 0.35, 0.09};
  drones[0].model.z = {0.011, 0.0, 0.30, 0.115};
  drones[0].model.yaw = {0.0140, 0.0, 0.18, 0.07};
  drones[0].position = core::Vec3(0.5, -0.3, 1.0);
  drones[0].yaw = 0.8;
  drones[0].noise = 0.001;                          // 1 mm (1 mrad) mocap noise
  drones[1].position = core::Vec3(-0.5, 0.3, 1.0);  // not flown: stays where it is
  const core::Vec3 p1 = drones[1].position;

  IdentFlight f;
  RecordingSink sink;
  const core::IdentPlan plan = core::make_ident_plan(1u, 0x0f);
  const int ticks = test::fly_identification(f, plan, drones, &sink);
  REQUIRE(ticks > 0);
  REQUIRE(sink.calls == 1);
  CHECK((drones[1].position - p1).norm() == 0.0);
  const IdentRecord& r = *sink.record;
  for (std::size_t s = 0; s < plan.count; ++s) CHECK(r.count[s] > 200);  // ~5.4 s at 50 Hz

  const auto results = daemon::fit_record(r, {"uav1", "uav2"});
  REQUIRE(results.size() == 4);
  for (std::size_t s = 0; s < 4; ++s) {
    const Axis axis = core::kAllAxes[s];
    const core::AxisModel& truth = drones[0].model.axis(axis);
    const core::AxisFit& fit = results[s].fit;
    INFO("axis " << core::name_of(core::kAxisNames, axis) << ": " << fit.error << " k "
                 << fit.model.k << " k_neg " << fit.model.k_neg << " tau " << fit.model.tau_s
                 << " d " << fit.model.delay_s);
    CHECK(results[s].drone == "uav1");
    CHECK(results[s].axis == axis);
    REQUIRE(fit.ok);
    CHECK(fit.model.k == Approx(truth.k).epsilon(0.05));
    CHECK(core::gain_for(fit.model, -1.0) == Approx(core::gain_for(truth, -1.0)).epsilon(0.05));
    CHECK(fit.model.tau_s == Approx(truth.tau_s).epsilon(0.05));
    CHECK(fit.model.delay_s == Approx(truth.delay_s).margin(0.010));
  }
  f.abort();
}

TEST_CASE("ident flight: the first step points away from the nearest drone on x and y") {
  const core::IdentParams q;
  const double yaw0 = 0.8;
  const core::Vec3 p0(1.0, 2.0, 1.0);
  for (const Axis axis : {Axis::x, Axis::y}) {
    for (const double side : {+1.0, -1.0}) {
      // The neighbour 0.9 m ahead (side +1) or behind (side -1) on the axis under test.
      const core::Vec3 nb = axis == Axis::x ? body_offset(p0, yaw0, 0.9 * side, 0.0, 0.0)
                                            : body_offset(p0, yaw0, 0.0, 0.9 * side, 0.0);
      const std::uint8_t mask = axis == Axis::x ? 1u : 2u;
      IdentFlight f;
      const char* why = "";
      REQUIRE(f.begin(core::make_ident_plan(1u, mask, q), 0.0, &why));
      REQUIRE_FALSE(f.advance(0.01, nullptr));
      f.target(at(p0, yaw0), &nb);
      REQUIRE_FALSE(f.advance(q.lead_s + 0.1, nullptr));  // the first step
      tello::RcCommand rc;
      core::LawState law;
      f.override(rc, law);
      const int u = axis == Axis::x ? rc.b : -rc.a;  // the law's axis input
      INFO("axis " << core::name_of(core::kAxisNames, axis) << " side " << side << " u " << u);
      CHECK(u * side < 0);  // away from the neighbour first
      REQUIRE_FALSE(f.advance(q.lead_s + q.step_s + 0.1, nullptr));  // then back
      f.override(rc, law);
      const int u2 = axis == Axis::x ? rc.b : -rc.a;
      CHECK(u2 * side > 0);
    }
  }
}
