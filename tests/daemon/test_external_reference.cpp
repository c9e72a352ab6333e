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
