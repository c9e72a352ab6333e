// sim.dynamics.spread and sim.truth_file: absent = off, defaults, values, errors naming the key.
#include <catch2/catch.hpp>

#include <string>

#include "skein/sim/sim_config.hpp"

using skein::core::UpAxis;
using skein::sim::parse_sim_settings;

namespace {

skein::sim::SimSettings parse(const std::string& yaml) {
  return parse_sim_settings(YAML::Load(yaml), "lab.yaml", UpAxis::Z);
}

}  // namespace

TEST_CASE("sim.dynamics.spread: absent is off, {} is on with the defaults and sim.seed") {
  const auto none = parse("seed: 9\n");
  CHECK_FALSE(none.spread.enabled);
  CHECK(none.truth_file.empty());
  const auto on = parse("seed: 9\ndynamics: {spread: {}}\n");
  CHECK(on.spread.enabled);
  CHECK(on.spread.seed == 9);
  CHECK(on.spread.k_pct == 30);
  CHECK(on.spread.tau_min_s == 0.25);
  CHECK(on.spread.tau_max_s == 0.6);
  CHECK(on.spread.delay_min_s == 0.06);
  CHECK(on.spread.delay_max_s == 0.16);
  const auto given = parse(
      "seed: 9\ntruth_file: /tmp/t.json\ndynamics:\n  tau_xy_s: 0.5\n  spread: {seed: 4, k_pct: "
      "10, "
      "tau_s: [0.3, 0.3], delay_s: [0, 0.2]}\n");
  CHECK(given.spread.enabled);
  CHECK(given.spread.seed == 4);
  CHECK(given.spread.k_pct == 10);
  CHECK(given.spread.tau_min_s == 0.3);
  CHECK(given.spread.tau_max_s == 0.3);
  CHECK(given.spread.delay_min_s == 0.0);
  CHECK(given.spread.delay_max_s == 0.2);
  CHECK(given.dynamics.tau_xy_s == 0.5);
  CHECK(given.truth_file == "/tmp/t.json");
}

TEST_CASE("bad sim.dynamics.spread keys give positioned errors naming the key") {
  struct Case {
    const char* yaml;
    const char* key;
  };
  const Case cases[] = {
      {"dynamics: {spread: {k_pct: 95}}\n", "sim.dynamics.spread.k_pct"},
      {"dynamics: {spread: {k_pct: -1}}\n", "sim.dynamics.spread.k_pct"},
      {"dynamics: {spread: {seed: -3}}\n", "sim.dynamics.spread.seed"},
      {"dynamics: {spread: {tau_s: [0.6, 0.2]}}\n", "sim.dynamics.spread.tau_s"},
      {"dynamics: {spread: {tau_s: [0, 0.3]}}\n", "sim.dynamics.spread.tau_s[0]"},
      {"dynamics: {spread: {tau_s: 0.3}}\n", "sim.dynamics.spread.tau_s"},
      {"dynamics: {spread: {tau_s: [0.2, 0.3, 0.4]}}\n", "sim.dynamics.spread.tau_s"},
      {"dynamics: {spread: {delay_s: [0.1, 1.5]}}\n", "sim.dynamics.spread.delay_s[1]"},
      {"dynamics: {spread: {delay_s: [x, 0.1]}}\n", "sim.dynamics.spread.delay_s[0]"},
      {"dynamics: {spread: {delay_s: [0.2, 0.1]}}\n", "sim.dynamics.spread.delay_s"},
      {"dynamics: {spread: {k_pc: 10}}\n", "k_pc"},
      {"dynamics: {spread: 3}\n", "sim.dynamics.spread"},
  };
  for (const auto& c : cases) {
    CAPTURE(c.yaml);
    try {
      parse(c.yaml);
      FAIL("expected an error");
    } catch (const std::runtime_error& e) {
      const std::string m = e.what();
      CAPTURE(m);
      CHECK(m.find(c.key) != std::string::npos);
      CHECK(m.find("lab.yaml:1:") != std::string::npos);
    }
  }
  SECTION("min > max says so") {
    CHECK_THROWS_WITH(parse("dynamics: {spread: {tau_s: [0.6, 0.2]}}\n"),
                      Catch::Contains("min must be <= max"));
  }
}
