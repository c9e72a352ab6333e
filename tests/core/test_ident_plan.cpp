// core/ident_plan.hpp: the identification schedule (segment order and count for the masks, the
// phases of a segment at their boundaries, the per-axis amplitudes, the ends of the flight).
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

#include "skein/core/ident_plan.hpp"

using namespace skein::core;

namespace {

// Binary-exact durations, so that the boundaries below are exact in floating point.
IdentParams exact_params() {
  IdentParams p;
  p.lead_s = 0.5;
  p.step_s = 1.0;
  p.settle_s = 2.0;
  p.amplitude_xy = 20.0;
  p.amplitude_z = 30.0;
  p.amplitude_yaw = 40.0;
  return p;
}

}  // namespace

TEST_CASE("ident plan: segments drone by drone, axes in x y z yaw order, only the masks' bits") {
  const IdentPlan p = make_ident_plan(0b101u, 0b1010u);  // drones 0 and 2; axes y and yaw
  REQUIRE(p.count == 4);
  CHECK(p.segments[0].drone == 0);
  CHECK(p.segments[0].axis == Axis::y);
  CHECK(p.segments[1].drone == 0);
  CHECK(p.segments[1].axis == Axis::yaw);
  CHECK(p.segments[2].drone == 2);
  CHECK(p.segments[2].axis == Axis::y);
  CHECK(p.segments[3].drone == 2);
  CHECK(p.segments[3].axis == Axis::yaw);
  CHECK(p.duration_s() == Approx(4.0 * p.params.segment_s()));

  const IdentPlan one = make_ident_plan(1u << 7, 0b0100u);
  REQUIRE(one.count == 1);
  CHECK(one.segments[0].drone == 7);
  CHECK(one.segments[0].axis == Axis::z);
}

TEST_CASE("ident plan: full masks fill the plan, bits past the limits are ignored") {
  const IdentPlan all = make_ident_plan(0xffffffffu, 0xffu);
  REQUIRE(all.count == kMaxIdentSegments);
  for (std::size_t s = 0; s < all.count; ++s) {
    CHECK(all.segments[s].drone == s / 4);
    CHECK(all.segments[s].axis == kAllAxes[s % 4]);
  }
  CHECK(make_ident_plan(1u << kMaxIdentDrones, 0x0f).count == 0);
  CHECK(make_ident_plan(1u, 0xf0).count == 0);
  CHECK(make_ident_plan(0u, 0x0f).count == 0);
}

TEST_CASE("ident plan: ident_at at the phase boundaries of each segment") {
  const IdentParams q = exact_params();
  const IdentPlan p = make_ident_plan(0b11u, 0x0fu, q);  // 8 segments
  REQUIRE(p.count == 8);
  const double seg = q.segment_s();
  REQUIRE(seg == 4.5);
  const double eps = 1e-9;
  for (std::size_t s = 0; s < p.count; ++s) {
    const double t0 = seg * static_cast<double>(s);
    const double a = q.amplitude(p.segments[s].axis);
    INFO("segment " << s);
    IdentNow n = ident_at(p, t0);  // the segment's first instant: hold
    CHECK_FALSE(n.done);
    CHECK(n.segment == s);
    CHECK(n.t_in == Approx(0.0).margin(1e-12));
    CHECK_FALSE(n.open_loop);
    CHECK(n.u == 0.0);
    n = ident_at(p, t0 + q.lead_s - eps);  // still the lead hold
    CHECK(n.segment == s);
    CHECK_FALSE(n.open_loop);
    n = ident_at(p, t0 + q.lead_s);  // +A starts
    CHECK(n.open_loop);
    CHECK(n.u == a);
    CHECK(n.t_in == Approx(q.lead_s));
    n = ident_at(p, t0 + q.lead_s + q.step_s - eps);
    CHECK(n.open_loop);
    CHECK(n.u == a);
    n = ident_at(p, t0 + q.lead_s + q.step_s);  // -A starts
    CHECK(n.open_loop);
    CHECK(n.u == -a);
    n = ident_at(p, t0 + q.lead_s + 2.0 * q.step_s - eps);
    CHECK(n.open_loop);
    CHECK(n.u == -a);
    n = ident_at(p, t0 + q.lead_s + 2.0 * q.step_s);  // the settle hold
    CHECK_FALSE(n.open_loop);
    CHECK(n.u == 0.0);
    CHECK(n.segment == s);
    n = ident_at(p, t0 + seg - eps);  // the segment's last instant
    CHECK_FALSE(n.done);
    CHECK(n.segment == s);
    CHECK_FALSE(n.open_loop);
  }
  CHECK_FALSE(ident_at(p, p.duration_s() - eps).done);
  CHECK(ident_at(p, p.duration_s() - eps).segment == p.count - 1);
  CHECK(ident_at(p, p.duration_s()).done);
  CHECK(ident_at(p, p.duration_s() + 100.0).done);
}

TEST_CASE("ident plan: each axis is driven with its own amplitude") {
  const IdentParams q = exact_params();
  const IdentPlan p = make_ident_plan(1u, 0x0fu, q);
  REQUIRE(p.count == 4);
  const double expected[] = {q.amplitude_xy, q.amplitude_xy, q.amplitude_z, q.amplitude_yaw};
  for (std::size_t s = 0; s < 4; ++s) {
    CHECK(q.amplitude(kAllAxes[s]) == expected[s]);
    const double t = q.segment_s() * static_cast<double>(s) + q.lead_s + 0.5 * q.step_s;
    const IdentNow up = ident_at(p, t);
    const IdentNow down = ident_at(p, t + q.step_s);
    CHECK(up.segment == s);
    CHECK(up.u == expected[s]);
    CHECK(down.u == -expected[s]);
  }
  CHECK(q.amplitude_xy != q.amplitude_z);  // the check above tells the axes apart
  CHECK(q.amplitude_z != q.amplitude_yaw);
}

TEST_CASE("ident plan: an empty plan is done at once, t < 0 and NaN are the start") {
  const IdentPlan empty = make_ident_plan(0u, 0u);
  CHECK(empty.duration_s() == 0.0);
  CHECK(ident_at(empty, 0.0).done);
  CHECK(ident_at(empty, 1.0).done);
  CHECK(ident_at(empty, -1.0).done);

  IdentParams zero;
  zero.lead_s = zero.step_s = zero.settle_s = 0.0;
  CHECK(ident_at(make_ident_plan(1u, 1u, zero), 0.0).done);  // no time to fly: done

  const IdentPlan p = make_ident_plan(1u, 0x0fu, exact_params());
  for (double t : {-1.0, -1e9, std::nan(""), -std::numeric_limits<double>::infinity()}) {
    INFO("t = " << t);
    const IdentNow n = ident_at(p, t);
    CHECK_FALSE(n.done);
    CHECK(n.segment == 0);
    CHECK(n.t_in == 0.0);
    CHECK_FALSE(n.open_loop);
    CHECK(n.u == 0.0);
  }
}
