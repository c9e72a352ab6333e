// skein-pidlab: the paper's numerical PID experiment (Sec. 3, Fig. 8/9). Runs every anti-windup
// strategy on the same saturated plant with the same gains and prints the step metrics.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>

#include "skein/core/pid.hpp"
#include "skein/pidlab/experiment.hpp"
#include "skein/pidlab/plant.hpp"
#include "skein/pidlab/report.hpp"

using namespace skein;

int main(int argc, char** argv) {
  std::string plants_help = "Plant model (|u| <= u_max on every plant):";
  for (auto k : pidlab::kAllPlants) plants_help += "\n  " + std::string(pidlab::describe(k));

  CLI::App app{
      "skein-pidlab: the paper's Fig. 8/9 experiment. Set-point step 0 -> 1000 at t = 0, a larger "
      "set-point (1200) at 400 ms as the disturbance, 1500 ms horizon, dt = 1 ms. Every "
      "anti-windup strategy (none, clamp, conditional, back_calculation, multi_type = eq. 11-12) "
      "runs with the same PID gains on the same saturated plant. Metrics: overshoot % (first "
      "set-point, before the disturbance), rise time 10->90 %, 2 % settling time, IAE (whole "
      "horizon), recovery time (from the disturbance until within 2 % of the new set-point). "
      "'-' / null: not reached within the run."};
  app.set_help_flag("-h,--help", "Print this help and exit");

  std::string plant_name = "lag_integrator";
  std::optional<double> plant_gain, plant_tau;
  auto g = pidlab::default_gains();
  pidlab::Scenario sc;
  double t_dist_ms = sc.t_dist_s * 1000.0, horizon_ms = sc.horizon_s * 1000.0,
         dt_ms = sc.dt_s * 1000.0;
  bool json = false;
  std::string csv;

  app.add_option("--plant", plant_name, plants_help)->capture_default_str();
  app.add_option("--plant-gain", plant_gain, "Override the plant gain");
  app.add_option("--plant-tau", plant_tau, "Override the plant time constant [s]");
  app.add_option("--kp", g.kp, "Proportional gain (u per unit of error)")->capture_default_str();
  app.add_option("--ki", g.ki, "Integral gain (u per unit*s)")->capture_default_str();
  app.add_option("--kd", g.kd, "Derivative gain (u per unit/s)")->capture_default_str();
  app.add_option("--u-max", g.u_max, "Actuator/output saturation |u| <= u_max")
      ->capture_default_str();
  app.add_option("--nu", g.nu, "multi_type band: eq. 11 rows split at nu*u_max, in (0,1)")
      ->capture_default_str();
  app.add_option("--e-max", g.e_max, "multi_type: error clamp for the integrated f (eq. 12)")
      ->capture_default_str();
  app.add_option("--i-max", g.i_max, "clamp: |Ki*I| <= i_max (0 = u_max)")->capture_default_str();
  app.add_option("--kb", g.kb, "back_calculation tracking gain [1/s] (0 = Ki/Kp)")
      ->capture_default_str();
  app.add_option("--d-cutoff", g.d_cutoff_hz, "Derivative low-pass cut-off [Hz] (0 = off)")
      ->capture_default_str();
  app.add_option("--setpoint", sc.setpoint, "First set-point (step at t = 0)")
      ->capture_default_str();
  app.add_option("--disturbance", sc.disturbance, "Second, larger set-point (the disturbance)")
      ->capture_default_str();
  app.add_option("--disturbance-ms", t_dist_ms, "When the second set-point starts [ms]")
      ->capture_default_str();
  app.add_option("--horizon-ms", horizon_ms, "Run length [ms]")->capture_default_str();
  app.add_option("--dt-ms", dt_ms, "Step of controller and plant [ms]")->capture_default_str();
  app.add_flag("--mt-hold-integral", g.mt_hold_integral,
               "multi_type row 3: keep the frozen Ki*I in the output (default: P + D only, eq. 11 "
               "as printed)");
  app.add_flag("--json", json,
               "Print a JSON object keyed by strategy: overshoot_pct, rise_time_ms, "
               "settling_time_ms, iae, recovery_time_ms (null = not reached)");
  app.add_option(
      "--csv", csv,
      "Write the time series: t_ms, setpoint, per strategy <s>_output, <s>_error, <s>_u");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  }

  auto kind = pidlab::plant_kind_from_string(plant_name);
  if (!kind) {
    std::cerr << "skein-pidlab: unknown plant '" << plant_name
              << "' (known: lag_integrator, first_order, integrator)\n";
    return 2;
  }
  auto plant = pidlab::default_plant(*kind);
  if (plant_gain) plant.gain = *plant_gain;
  if (plant_tau) plant.tau_s = *plant_tau;
  plant.u_max = g.u_max;
  if (!std::isfinite(plant.gain) || plant.gain == 0.0) {
    std::cerr << "skein-pidlab: --plant-gain must be finite and non-zero\n";
    return 2;
  }
  if (!std::isfinite(plant.tau_s) || plant.tau_s < 0.0) {
    std::cerr << "skein-pidlab: --plant-tau must be finite and >= 0\n";
    return 2;
  }
  sc.t_dist_s = t_dist_ms / 1000.0;
  sc.horizon_s = horizon_ms / 1000.0;
  sc.dt_s = dt_ms / 1000.0;
  if (auto err = core::check_gains(g); !err.empty()) {
    std::cerr << "skein-pidlab: " << err << '\n';
    return 2;
  }
  if (auto err = pidlab::check_scenario(sc); !err.empty()) {
    std::cerr << "skein-pidlab: " << err << '\n';
    return 2;
  }

  const auto results = pidlab::run_all(plant, g, sc);

  if (!csv.empty() && !pidlab::write_csv(csv, results)) {
    std::cerr << "skein-pidlab: cannot write CSV file '" << csv << "'\n";
    return 2;
  }
  if (json) {
    std::cout << pidlab::metrics_json(results).dump(2) << '\n';
    return 0;
  }
  std::fputs(pidlab::metrics_table(plant, g, sc, t_dist_ms, horizon_ms, dt_ms, results).c_str(),
             stdout);
  return 0;
}
