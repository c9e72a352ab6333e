// The paper's Fig. 8/9 claim, computed from the simulation: on the default plant the multi-type
// PID (eq. 11-12) beats the unmodified PID on overshoot, settling and recovery.
#include <catch2/catch.hpp>
#include <limits>

#include "skein/pidlab/experiment.hpp"

using namespace skein;
using namespace skein::pidlab;

namespace {
const StrategyResult& find(const std::vector<StrategyResult>& rs, core::AntiWindup a) {
  for (const auto& r : rs)
    if (r.trace.strategy == a) return r;
  FAIL("strategy missing from run_all");
  return rs.front();
}
double or_inf(const std::optional<double>& v) {
  return v ? *v : std::numeric_limits<double>::infinity();
}
}  // namespace

TEST_CASE("pidlab: multi_type beats none on the default plant (overshoot, settling, recovery)",
          "[pidlab]") {
  const Scenario sc;
  const auto rs = run_all(default_plant(PlantKind::lag_integrator), default_gains(), sc);
  REQUIRE(rs.size() == std::size(core::kAllAntiWindup));
  const auto& none = find(rs, core::AntiWindup::none).metrics;
  const auto& mt = find(rs, core::AntiWindup::multi_type).metrics;
  // The plain PID must visibly wind up for the comparison to mean anything.
  CHECK(none.overshoot_pct > 10.0);
  CHECK(mt.overshoot_pct < none.overshoot_pct);
  REQUIRE(mt.settling_time_s.has_value());
  CHECK(*mt.settling_time_s < or_inf(none.settling_time_s));
  REQUIRE(mt.recovery_time_s.has_value());
  CHECK(*mt.recovery_time_s < or_inf(none.recovery_time_s));
  CHECK(mt.iae < none.iae);
  // And multi_type went through all three rows of eq. 11 on the way.
  for (int c : mt.regime_counts) CHECK(c > 0);
}

TEST_CASE("pidlab: every strategy on every plant keeps |u| <= u_max and a finite output",
          "[pidlab]") {
  const Scenario sc;
  const auto g = default_gains();
  for (PlantKind k : kAllPlants) {
    const auto rs = run_all(default_plant(k), g, sc);
    for (const auto& r : rs) {
      INFO(to_string(k) << " / " << core::to_string(r.trace.strategy));
      REQUIRE(r.trace.t_s.size() == 1501);
      CHECK(r.metrics.max_abs_command <= g.u_max);
      CHECK(r.metrics.max_abs_command > 0.0);
      for (double y : r.trace.output) REQUIRE(std::isfinite(y));
    }
  }
}

TEST_CASE("pidlab: the scenario steps the set-point at t_dist and error = setpoint - output",
          "[pidlab]") {
  Scenario sc;
  const auto tr = simulate(default_plant(PlantKind::lag_integrator), default_gains(),
                           core::AntiWindup::none, sc);
  REQUIRE(tr.t_s.size() == 1501);
  CHECK(tr.setpoint[399] == sc.setpoint);
  CHECK(tr.setpoint[400] == sc.disturbance);
  CHECK(tr.t_s[400] == Approx(0.4));
  for (std::size_t k = 0; k < tr.t_s.size(); k += 97)
    CHECK(tr.error[k] == Approx(tr.setpoint[k] - tr.output[k]));
  CHECK(tr.output[0] == 0.0);
}

TEST_CASE("pidlab: bad scenarios are rejected with the field named", "[pidlab]") {
  Scenario s;
  CHECK(check_scenario(s).empty());
  s.dt_s = 0.0;
  CHECK(check_scenario(s).find("dt") != std::string::npos);
  s = Scenario{};
  s.t_dist_s = 2.0;  // beyond the horizon
  CHECK(check_scenario(s).find("disturbance time") != std::string::npos);
  s = Scenario{};
  s.horizon_s = 1e9;
  CHECK(check_scenario(s).find("horizon") != std::string::npos);
  s = Scenario{};
  s.setpoint = 0.0;
  CHECK(check_scenario(s).find("setpoint") != std::string::npos);
  // simulate refuses instead of running a bad scenario.
  s.setpoint = std::numeric_limits<double>::quiet_NaN();
  CHECK(simulate(default_plant(PlantKind::integrator), default_gains(), core::AntiWindup::none, s)
            .t_s.empty());
}
