// The external leader reference through the real ControlStep (trajectory "external"): the
// leader flies to it, a reference outside the geofence is clamped, the set-point never moves
// faster than safety.max_speed_mps, and a silent reference holds, then lands the fleet.
#include <catch2/catch.hpp>

#include "fake_lab.hpp"

using skein::core::FleetState;
using skein::daemon::OpKind;

namespace {
std::unique_ptr<skein::config::Config> dds_config() {
  auto cfg = skein::test::make_config(3);
  cfg->dds.enabled = true;
  return cfg;
}
}  // namespace

TEST_CASE("external reference: refused unless dds is enabled") {
  skein::test::FakeLab lab(3);
  const auto r = lab.request(OpKind::start, "", "external");
  CHECK_FALSE(r.accepted);
  CHECK(std::string(r.reason).find("unknown trajectory 'external'") != std::string::npos);
}

TEST_CASE("external reference: the leader flies it within the speed limit and the geofence") {
  auto cfg = dds_config();
  cfg->safety.max_speed_mps = 0.5;
  const double top = cfg->safety.geofence_max.z() - skein::core::kReferenceFenceMargin_m;
  skein::test::FakeLab lab(3, std::move(cfg));
  lab.reference.x = 1.0;
  lab.reference.y = 0.5;
  lab.reference.z = 1.2;
  lab.fresh_reference = true;
  REQUIRE(lab.request(OpKind::start, "", "external").accepted);
  lab.run(12.0);
  REQUIRE(lab.step().supervisor().state() == FleetState::flying);
  CHECK(std::string(lab.out().fleet.trajectory) == "external");
  lab.run(6.0);
  const auto& L = lab.drone(0);
  CHECK(L.p.x() == Approx(1.0).margin(0.1));
  CHECK(L.p.y() == Approx(0.5).margin(0.1));
  CHECK(L.p.z() == Approx(1.2).margin(0.1));

  // A jump far above the fence: the set-point climbs at 0.5 m/s at most, up to the fence's top.
  lab.reference.z = 50.0;
  double prev = lab.out().views[0].setpoint[2];
  double fastest = 0.0;
  for (int k = 0; k < 200; ++k) {
    lab.tick();
    const double z = lab.out().views[0].setpoint[2];
    fastest = std::max(fastest, (z - prev) / skein::test::FakeLab::kDt);
    prev = z;
  }
  CHECK(fastest <= 0.5 + 1e-9);
  CHECK(fastest > 0.4);  // it did move
  CHECK(prev == Approx(top).margin(1e-6));
  CHECK(lab.step().supervisor().state() == FleetState::flying);
}

TEST_CASE("external reference: silent -> the fleet holds, then lands") {
  auto cfg = dds_config();
  const double timeout = cfg->dds.reference_timeout_s;
  const double grace = cfg->safety.leader_land_timeout_s - cfg->safety.leader_hold_timeout_s;
  skein::test::FakeLab lab(3, std::move(cfg));
  lab.reference.z = 1.0;
  lab.fresh_reference = true;
  REQUIRE(lab.request(OpKind::start, "", "external").accepted);
  lab.run(12.0);
  REQUIRE(lab.step().supervisor().state() == FleetState::flying);
  lab.fresh_reference = false;
  lab.run(timeout - 0.1);
  CHECK(lab.step().supervisor().state() == FleetState::flying);
  lab.run(0.2);
  CHECK(lab.step().supervisor().state() == FleetState::holding);
  lab.run(grace);
  CHECK(lab.step().supervisor().state() == FleetState::landing);
}

namespace {
// A path pose `dt_s` after `t0_s` (FakeLab time, s) at (x, y, z) with yaw.
skein::core::PathPose pose_at(double t0_s, double dt_s, double x, double y, double z, double yaw) {
  return {x, y, z, yaw, static_cast<std::int64_t>((t0_s + dt_s) * 1e9)};
}
}  // namespace

TEST_CASE("external reference: the leader flies a Path on its stamps, then holds and lands") {
  auto cfg = dds_config();
  const double timeout = cfg->dds.reference_timeout_s;
  const double grace = cfg->safety.leader_land_timeout_s - cfg->safety.leader_hold_timeout_s;
  skein::test::FakeLab lab(3, std::move(cfg));
  lab.reference.z = 1.0;
  lab.fresh_reference = true;
  REQUIRE(lab.request(OpKind::start, "", "external").accepted);
  lab.run(12.0);
  REQUIRE(lab.step().supervisor().state() == FleetState::flying);
  lab.run(3.0);  // settle on the PoseStamped hover point

  // The publisher switches to a Path (newer than its last PoseStamped): 0.25 m/s legs, a turn.
  lab.fresh_reference = false;
  const double t0 = lab.t();
  skein::core::ReferencePath path;
  path.poses[0] = pose_at(t0, 1.0, 0.0, 0.0, 1.0, 0.0);
  path.poses[1] = pose_at(t0, 5.0, 1.0, 0.0, 1.0, 0.5);
  path.poses[2] = pose_at(t0, 9.0, 1.0, 1.0, 1.2, 0.5);
  path.poses[3] = pose_at(t0, 12.0, 1.0, 1.0, 1.2, 0.5);  // 3 s there
  path.count = 4;
  path.seq = 1;
  path.receive_ns = static_cast<std::int64_t>(t0 * 1e9);
  REQUIRE(skein::core::validate_path(path) == nullptr);
  lab.path = &path;

  // The set-point is the path sampled at the loop's time (the legs are far below the speed
  // limit, so the limiter passes them unchanged).
  double worst = 0.0;
  while (lab.t() < t0 + 12.0) {
    lab.tick();
    const auto want = skein::core::sample_path(path, static_cast<std::int64_t>(lab.t() * 1e9));
    const auto& sp = lab.out().views[0].setpoint;
    worst = std::max(
        {worst, std::abs(sp[0] - want.x), std::abs(sp[1] - want.y), std::abs(sp[2] - want.z)});
  }
  CHECK(worst < 1e-6);
  CHECK(lab.step().supervisor().state() == FleetState::flying);
  const auto& L = lab.drone(0);
  CHECK(L.p.x() == Approx(1.0).margin(0.1));
  CHECK(L.p.y() == Approx(1.0).margin(0.1));
  CHECK(L.p.z() == Approx(1.2).margin(0.1));
  CHECK(L.yaw == Approx(0.5).margin(0.1));

  // The path's last stamp is past: after reference_timeout_s the fleet holds, then lands.
  lab.run(timeout - 0.1);
  CHECK(lab.step().supervisor().state() == FleetState::flying);
  lab.run(0.2);
  CHECK(lab.step().supervisor().state() == FleetState::holding);
  lab.run(grace);
  CHECK(lab.step().supervisor().state() == FleetState::landing);
}
