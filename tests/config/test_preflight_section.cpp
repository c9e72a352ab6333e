// The `preflight:` section: defaults when absent, every key read, errors at file:line:col, and
// the limits preflight takes from safety: and mocap: (config::preflight_limits).
#include <catch2/catch.hpp>

#include <cmath>

#include "skein/config/to_parts.hpp"
#include "test_loader_helpers.hpp"

using namespace skein::config;
using namespace skein::config::test;

namespace {
const std::string kSection = R"(preflight:
  battery_margin_pct: 8
  floor_tolerance_m: 0.1
  max_tilt_deg: 15
  min_state_hz: 6
  max_state_age_s: 0.5
  max_body_age_s: 0.1
  mocap_min_rate_ratio: 0.7
  mocap_max_latency_ms: 30
  settle_s: 1.5
)";
}  // namespace

TEST_CASE("preflight section: absent keeps core's defaults, present is read key by key") {
  const LoadResult plain = load_config_string(kBase, "base.yaml");
  REQUIRE(plain.ok());
  const PreflightConfig d{};
  CHECK(plain.config->preflight.battery_margin_pct == d.battery_margin_pct);
  CHECK(plain.config->preflight.max_tilt_rad == d.max_tilt_rad);
  CHECK(plain.config->preflight.settle_s == d.settle_s);

  const LoadResult r = load_config_string(kBase + kSection, "pf.yaml");
  INFO(format_errors(r.errors));
  REQUIRE(r.ok());
  const PreflightConfig& p = r.config->preflight;
  CHECK(p.battery_margin_pct == 8);
  CHECK(p.floor_tolerance_m == 0.1);
  CHECK(p.max_tilt_rad == Approx(15 * M_PI / 180));
  CHECK(p.min_state_hz == 6);
  CHECK(p.max_state_age_s == 0.5);
  CHECK(p.max_body_age_s == 0.1);
  CHECK(p.mocap_min_rate_ratio == 0.7);
  CHECK(p.mocap_max_latency_ms == 30);
  CHECK(p.settle_s == 1.5);
}

TEST_CASE("preflight section: bad values are reported at the value with the rule") {
  const std::string base = kBase + kSection;
  const auto check = [&](const char* what, const std::string& from, const std::string& to,
                         const std::string& path, const std::string& target,
                         const std::string& message) {
    check_rule({what, from, to, path, to, target, message}, base);
  };
  check("margin above 100", "battery_margin_pct: 8", "battery_margin_pct: 120",
        "preflight.battery_margin_pct", "120", "[0, 100]");
  check("tilt 0", "max_tilt_deg: 15", "max_tilt_deg: 0", "preflight.max_tilt_deg", "0", "(0, 90]");
  check("ratio above 1", "mocap_min_rate_ratio: 0.7", "mocap_min_rate_ratio: 1.5",
        "preflight.mocap_min_rate_ratio", "1.5", "[0, 1]");
  check("text for a number", "min_state_hz: 6", "min_state_hz: ten", "preflight.min_state_hz",
        "ten", "expected a number");
  check("a typo", "settle_s: 1.5", "setle_s: 1.5", "preflight.setle_s", "setle_s",
        "did you mean 'settle_s'");
}

TEST_CASE("preflight limits: the geofence, separation, battery floor, mocap rate and up axis") {
  const std::string text =
      edit(edit(kBase, "  up_axis: z", "  up_axis: y"), "  min_separation_m: 0.5",
           "  min_separation_m: 0.7\n  battery_floor_pct: 22");
  const LoadResult r = load_config_string(text, "pf.yaml");
  INFO(format_errors(r.errors));
  REQUIRE(r.ok());
  const skein::core::PreflightLimits l = preflight_limits(*r.config);
  CHECK(l.geofence_min == skein::core::Vec3(-3, -3, 0));
  CHECK(l.geofence_max == skein::core::Vec3(3, 3, 2.5));
  CHECK(l.min_separation_m == 0.7);
  CHECK(l.battery_floor_pct == 22);
  CHECK(l.mocap_rate_hz == 120);
  CHECK(l.up_axis == skein::core::UpAxis::Y);
  CHECK(l.airborne_tof_cm == 30);  // the Tello link's own rule
  CHECK(l.state_window_s == 2.0);  // tello::LinkQuality's window
}
