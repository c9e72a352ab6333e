// The external leader reference's rules: staleness, the geofence clamp and the speed limit.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

#include "skein/core/external_reference.hpp"

using namespace skein::core;

namespace {
ReferenceSample at(double x, double y, double z, double yaw, double t_s) {
  ReferenceSample r;
  r.x = x;
  r.y = y;
  r.z = z;
  r.yaw = yaw;
  r.receive_ns = static_cast<std::int64_t>(t_s * 1e9);
  return r;
}
}  // namespace

TEST_CASE("external reference: its age counts from its last sample or from when it was selected") {
  const ReferenceSample none;
  CHECK(reference_age(none, 10.0, 10.4) == Approx(0.4));  // silent since selected at 10 s
  const ReferenceSample r = at(0, 0, 1, 0, 12.0);
  CHECK(reference_age(r, 10.0, 12.25) == Approx(0.25));
  CHECK(reference_age(r, 13.0, 13.1) == Approx(0.1));  // selected after its last sample
}

TEST_CASE("external reference: its timeout lines up with the leader's hold timeout") {
  // timeout 0.5 s, hold 0.3 s: a 0.6 s old reference is as lost as a 0.4 s mocap loss.
  CHECK(leader_age(0.01, 0.6, 0.5, 0.3) == Approx(0.4));
  CHECK(leader_age(0.01, 0.2, 0.5, 0.3) == Approx(0.01));   // fresh: the mocap age
  CHECK(leader_age(0.9, 0.6, 0.5, 0.3) == Approx(0.9));     // the mocap loss is worse
  CHECK(leader_age(0.05, -1.0, 0.5, 0.3) == Approx(0.05));  // no external reference
}

TEST_CASE("external reference: clamped inside the geofence by the margin") {
  ReferenceLimits lim;
  lim.geofence_min = Vec3(-3, -3, 0);
  lim.geofence_max = Vec3(3, 3, 2.5);
  const Vec3 c = clamp_to_fence(Vec3(10, -10, 5), lim);
  CHECK(c.x() == Approx(3 - kReferenceFenceMargin_m));
  CHECK(c.y() == Approx(-3 + kReferenceFenceMargin_m));
  CHECK(c.z() == Approx(2.5 - kReferenceFenceMargin_m));
  CHECK(clamp_to_fence(Vec3(1, 2, 1), lim).isApprox(Vec3(1, 2, 1)));
}

TEST_CASE("external reference: the target moves towards it at most at the speed limit") {
  ReferenceLimits lim;
  lim.max_speed_mps = 1.0;
  const Vec3 prev(0, 0, 1);
  // 2 m away, 0.1 s tick: 0.1 m this tick, with that velocity as feed-forward.
  const Target t = reference_target(at(2, 0, 1, 0.5, 1.0), prev, 0.0, 0.1, lim);
  CHECK(t.position.isApprox(Vec3(0.1, 0, 1)));
  CHECK(t.velocity.isApprox(Vec3(1.0, 0, 0)));
  CHECK(t.yaw == Approx(0.5));
  // Within one step: reached exactly.
  const Target near = reference_target(at(0.05, 0, 1, 0, 1.0), prev, 0.0, 0.1, lim);
  CHECK(near.position.isApprox(Vec3(0.05, 0, 1)));
  // Outside the fence: towards the clamped point, never past it.
  Vec3 p = prev;
  for (int k = 0; k < 100; ++k)
    p = reference_target(at(0, 0, 9, 0, 1.0), p, 0.0, 0.1, lim).position;
  CHECK(p.z() == Approx(lim.geofence_max.z() - kReferenceFenceMargin_m));
}

TEST_CASE("external reference: none yet, or non-finite, keeps the previous target at rest") {
  ReferenceLimits lim;
  const Vec3 prev(1, 2, 1);
  const Target none = reference_target(ReferenceSample{}, prev, 0.7, 0.1, lim);
  CHECK(none.position.isApprox(prev));
  CHECK(none.yaw == Approx(0.7));
  CHECK(none.velocity.isZero());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Target bad = reference_target(at(nan, 0, 1, 0, 1.0), prev, 0.7, 0.1, lim);
  CHECK(bad.position.isApprox(prev));
  CHECK(bad.yaw == Approx(0.7));
}
