// The external leader reference as a timed path: validation, and sampling before the first
// stamp, between stamps (linear position, shortest-arc yaw), after the last; the latest of a
// PoseStamped and a Path wins.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <numbers>

#include "skein/core/geometry.hpp"
#include "skein/core/reference_path.hpp"

using namespace skein::core;

namespace {
constexpr std::int64_t kS = 1'000'000'000;

ReferencePath path_of(std::initializer_list<PathPose> poses, std::int64_t receive_ns = 1) {
  ReferencePath p;
  for (const PathPose& q : poses) p.poses[p.count++] = q;
  p.receive_ns = receive_ns;
  p.seq = 7;
  return p;
}
}  // namespace

TEST_CASE("reference path: validation names what is wrong") {
  CHECK(validate_path(ReferencePath{}) != nullptr);  // no poses
  CHECK(validate_path(path_of({{0, 0, 1, 0, kS}})) == nullptr);
  CHECK(validate_path(path_of({{0, 0, 1, 0, kS}, {1, 0, 1, 0, 2 * kS}})) == nullptr);
  // Duplicate and unsorted stamps.
  const char* dup = validate_path(path_of({{0, 0, 1, 0, kS}, {1, 0, 1, 0, kS}}));
  REQUIRE(dup != nullptr);
  CHECK(std::string(dup).find("strictly increase") != std::string::npos);
  CHECK(validate_path(path_of({{0, 0, 1, 0, 2 * kS}, {1, 0, 1, 0, kS}})) != nullptr);
  CHECK(validate_path(path_of({{0, 0, 1, 0, kS}, {1, 0, 1, 0, 3 * kS}, {2, 0, 1, 0, 2 * kS}})) !=
        nullptr);
  // Too many poses (a record the bridge never fills; the check still holds).
  ReferencePath big = path_of({{0, 0, 1, 0, kS}});
  big.count = kMaxPathPoses + 1;
  CHECK(validate_path(big) != nullptr);
  // Non-finite values in every field of every position of a 3-pose path.
  const double bad[] = {std::numeric_limits<double>::quiet_NaN(),
                        std::numeric_limits<double>::infinity(),
                        -std::numeric_limits<double>::infinity()};
  for (double b : bad)
    for (int k = 0; k < 3; ++k)
      for (int field = 0; field < 4; ++field) {
        ReferencePath p = path_of({{0, 0, 1, 0, kS}, {1, 0, 1, 0, 2 * kS}, {2, 0, 1, 0, 3 * kS}});
        PathPose& q = p.poses[k];
        (field == 0 ? q.x : field == 1 ? q.y : field == 2 ? q.z : q.yaw) = b;
        INFO("pose " << k << " field " << field << " value " << b);
        CHECK(validate_path(p) != nullptr);
        CHECK(sample_path(p, 2 * kS).receive_ns == 0);  // refused: no reference at all
      }
}

TEST_CASE("reference path: before the first stamp, between, after the last") {
  const ReferencePath p =
      path_of({{0, 0, 1, 0, 10 * kS}, {2, -4, 2, 0.5, 12 * kS}, {2, 0, 0.5, 1.0, 16 * kS}});
  // Before: the first pose, fresh (the path still has a future).
  for (std::int64_t t : {std::int64_t{0}, 5 * kS, 10 * kS - 1, 10 * kS}) {
    const ReferenceSample r = sample_path(p, t);
    CHECK(r.x == 0.0);
    CHECK(r.y == 0.0);
    CHECK(r.z == 1.0);
    CHECK(r.yaw == 0.0);
    CHECK(r.receive_ns == t);
    CHECK(r.seq == 7);
  }
  // Between: a sweep of each segment against the lerp written out.
  for (int seg = 0; seg < 2; ++seg) {
    const PathPose& a = p.poses[seg];
    const PathPose& b = p.poses[seg + 1];
    for (int i = 0; i <= 20; ++i) {
      const double f = i / 20.0;
      const auto t = a.t_ns + static_cast<std::int64_t>(f * static_cast<double>(b.t_ns - a.t_ns));
      const ReferenceSample r = sample_path(p, t);
      INFO("segment " << seg << " f " << f);
      CHECK(r.x == Approx(a.x + f * (b.x - a.x)).margin(1e-9));
      CHECK(r.y == Approx(a.y + f * (b.y - a.y)).margin(1e-9));
      CHECK(r.z == Approx(a.z + f * (b.z - a.z)).margin(1e-9));
      CHECK(r.yaw == Approx(a.yaw + f * (b.yaw - a.yaw)).margin(1e-9));
      CHECK(r.receive_ns == t);
    }
  }
  // After the last stamp: the last pose, and its age grows from the last stamp (staleness).
  for (std::int64_t t : {16 * kS, 17 * kS, 100 * kS}) {
    const ReferenceSample r = sample_path(p, t);
    CHECK(r.x == 2.0);
    CHECK(r.y == 0.0);
    CHECK(r.z == 0.5);
    CHECK(r.yaw == 1.0);
    CHECK(r.receive_ns == 16 * kS);
    CHECK(reference_age(r, 0.0, static_cast<double>(t) * 1e-9) ==
          Approx(static_cast<double>(t - 16 * kS) * 1e-9));
  }
  // One pose: a point with a time, fresh until then, ageing after.
  const ReferencePath one = path_of({{1, 2, 1.5, -0.3, 10 * kS}});
  CHECK(sample_path(one, 9 * kS).receive_ns == 9 * kS);
  CHECK(sample_path(one, 11 * kS).receive_ns == 10 * kS);
  CHECK(sample_path(one, 11 * kS).x == 1.0);
}

TEST_CASE("reference path: yaw takes the shortest arc across +-pi") {
  const double pi = std::numbers::pi;
  // From +170 deg to -170 deg: through 180, never through 0.
  for (double y0 : {pi - 0.17, -pi + 0.17, 3.0, -3.0, 0.2})
    for (double d : {-0.34, -0.1, 0.1, 0.34, 1.0}) {
      const double y1 = wrap_angle(y0 + d);
      const ReferencePath p = path_of({{0, 0, 1, y0, 0}, {0, 0, 1, y1, 10 * kS}});
      for (int i = 0; i <= 10; ++i) {
        const double f = i / 10.0;
        const double yaw = sample_path(p, static_cast<std::int64_t>(f * 10.0 * 1e9)).yaw;
        INFO("y0 " << y0 << " d " << d << " f " << f);
        CHECK(std::abs(wrap_angle(yaw - (y0 + f * d))) < 1e-9);
        CHECK(yaw > -pi - 1e-12);
        CHECK(yaw <= pi + 1e-12);
      }
    }
}

TEST_CASE("reference path: the latest of a PoseStamped and a Path is flown") {
  ReferenceSample pose;
  pose.x = 5;
  pose.z = 1;
  pose.receive_ns = 20 * kS;
  const ReferencePath older = path_of({{1, 0, 1, 0, 30 * kS}}, 19 * kS);
  const ReferencePath newer = path_of({{1, 0, 1, 0, 30 * kS}}, 21 * kS);
  CHECK(choose_reference(pose, nullptr, 25 * kS).x == 5.0);
  CHECK(choose_reference(pose, &older, 25 * kS).x == 5.0);
  CHECK(choose_reference(pose, &newer, 25 * kS).x == 1.0);
  CHECK(choose_reference(pose, &newer, 25 * kS).receive_ns == 25 * kS);
  const ReferencePath none;
  CHECK(choose_reference(pose, &none, 25 * kS).x == 5.0);  // no path received
  CHECK(choose_reference(ReferenceSample{}, &older, 25 * kS).x == 1.0);
}
