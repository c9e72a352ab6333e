// The identification fit (core/identify.hpp) on synthetic records: the model simulated with
// advance() in fine steps (0.1 ms, the delayed input taken at each step's midpoint), commands at
// 50 Hz, measurements at 120 Hz with seeded Gaussian noise; the fit must recover the parameters
// it was made with, report sane standard errors, and refuse records it cannot fit.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "skein/core/identify.hpp"

using namespace skein::core;

namespace {

struct Truth {
  AxisModel m;
  double p0 = 0.0, v0 = 0.0;  // state at t = 0, the first measurement
};

struct Record {
  std::vector<CommandSample> commands;
  std::vector<PositionSample> positions;
};

// The command law: u at time t given the measured position (t < 0: before the record).
using Law = std::function<double(double t, double p_measured)>;

// Commands every 20 ms from -0.5 s, measurements every 1/120 s from 0 to `duration`.
Record simulate(const Truth& truth, const Law& law, double noise_m, unsigned seed,
                double duration = 10.0) {
  constexpr double kCmdPeriod = 0.02, kMeasPeriod = 1.0 / 120.0, kFine = 1e-4, kStart = -0.5;
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_m);
  Record r;
  AxisState s{truth.p0, truth.v0};
  double p_measured = truth.p0;
  for (int j = 0; kStart + j * kCmdPeriod < 0.0; ++j) {
    const double t = kStart + j * kCmdPeriod;
    r.commands.push_back({t, law(t, p_measured)});
  }
  // The command in effect at time s (the last sent at or before s - d).
  auto effective = [&](double at) {
    double u = 0.0;
    for (auto it = r.commands.rbegin(); it != r.commands.rend(); ++it) {
      if (it->t <= at - truth.m.delay_s) {
        u = it->u;
        break;
      }
    }
    return u;
  };
  double now = 0.0;
  const int n = static_cast<int>(duration / kMeasPeriod);
  for (int i = 0; i < n; ++i) {
    const double t_meas = i * kMeasPeriod;
    while (now < t_meas) {
      const double next_cmd = kStart + static_cast<double>(r.commands.size()) * kCmdPeriod;
      if (next_cmd <= now) r.commands.push_back({next_cmd, law(next_cmd, p_measured)});
      const double h = std::min(kFine, t_meas - now);
      advance(truth.m, s, effective(now + h / 2.0), h);
      now += h;
    }
    p_measured = s.p + noise(rng);
    r.positions.push_back({t_meas, p_measured});
  }
  return r;
}

// The identification manoeuvre: hold (law zero), +a for 1.5 s from 2 s, -a for 1.5 s, hold.
Law step_pair(double a, Law hold = {}) {
  return [a, hold](double t, double p) {
    if (t >= 2.0 && t < 3.5) return a;
    if (t >= 3.5 && t < 5.0) return -a;
    return (hold && t >= 0.0) ? hold(t, p) : 0.0;
  };
}

FitOptions symmetric() {
  FitOptions o;
  o.asymmetric = false;
  return o;
}

struct Case {
  double k, tau, d, a;
};

}  // namespace

TEST_CASE("identify: recovers k, tau and d over the flight ranges, with and without asymmetry",
          "[identify]") {
  const Case c = GENERATE(Case{0.0105, 0.25, 0.06, 20.0}, Case{0.015, 0.40, 0.10, 25.0},
                          Case{0.0195, 0.60, 0.16, 30.0}, Case{0.0195, 0.25, 0.16, 20.0},
                          Case{0.0105, 0.60, 0.06, 30.0}, Case{0.0155, 0.15, 0.10, 25.0});
  const bool asym = GENERATE(false, true);
  Truth truth{{c.k, asym ? 0.8 * c.k : 0.0, c.tau, c.d}, 0.7, 0.05};
  const Record r = simulate(truth, step_pair(c.a), 1e-3, 42);
  const AxisFit fit = fit_axis(r.commands, r.positions, asym ? FitOptions{} : symmetric());
  INFO("k " << c.k << " tau " << c.tau << " d " << c.d << " asym " << asym << ": fit k "
            << fit.model.k << " k_neg " << fit.model.k_neg << " tau " << fit.model.tau_s << " d "
            << fit.model.delay_s << " (" << fit.error << ")");
  REQUIRE(fit.ok);
  CHECK(fit.samples == r.positions.size());
  CHECK(fit.model.k == Approx(c.k).epsilon(0.05));
  CHECK(fit.model.tau_s == Approx(c.tau).epsilon(0.05));
  CHECK(std::abs(fit.model.delay_s - c.d) < 0.010);
  if (asym) {
    CHECK(fit.model.k_neg == Approx(0.8 * c.k).epsilon(0.05));
  } else {
    CHECK(fit.model.k_neg == 0.0);
    CHECK(fit.k_neg_sd == 0.0);
  }
  CHECK(fit.rms_m == Approx(1e-3).epsilon(0.2));  // the residual is the noise
  CHECK(check_model(fit.model).empty());
}

TEST_CASE("identify: standard errors are non-zero and cover the truth within 4 sd", "[identify]") {
  const Case c = GENERATE(Case{0.015, 0.40, 0.10, 25.0}, Case{0.0105, 0.25, 0.06, 20.0},
                          Case{0.0195, 0.60, 0.16, 30.0});
  const unsigned seed = GENERATE(1u, 2u, 3u);
  Truth truth{{c.k, 0.8 * c.k, c.tau, c.d}, -0.3, -0.1};
  const Record r = simulate(truth, step_pair(c.a), 1e-3, seed);
  const AxisFit fit = fit_axis(r.commands, r.positions);
  REQUIRE(fit.ok);
  INFO("k " << fit.model.k << " +- " << fit.k_sd << ", k_neg " << fit.model.k_neg << " +- "
            << fit.k_neg_sd << ", tau " << fit.model.tau_s << " +- " << fit.tau_sd << ", d "
            << fit.model.delay_s << " +- " << fit.delay_sd);
  for (double sd : {fit.k_sd, fit.k_neg_sd, fit.tau_sd, fit.delay_sd}) {
    CHECK(sd > 0.0);
    CHECK(std::isfinite(sd));
  }
  CHECK(std::abs(fit.model.k - c.k) < 4.0 * fit.k_sd);
  CHECK(std::abs(fit.model.k_neg - 0.8 * c.k) < 4.0 * fit.k_neg_sd);
  CHECK(std::abs(fit.model.tau_s - c.tau) < 4.0 * fit.tau_sd);
  CHECK(std::abs(fit.model.delay_s - c.d) < 4.0 * fit.delay_sd);
}

TEST_CASE("identify: more measurement noise gives larger standard errors", "[identify]") {
  Truth truth{{0.015, 0.012, 0.4, 0.1}, 0.0, 0.0};
  const AxisFit quiet = [&] {
    const Record r = simulate(truth, step_pair(25.0), 1e-3, 7);
    return fit_axis(r.commands, r.positions);
  }();
  const AxisFit noisy = [&] {
    const Record r = simulate(truth, step_pair(25.0), 4e-3, 7);
    return fit_axis(r.commands, r.positions);
  }();
  REQUIRE(quiet.ok);
  REQUIRE(noisy.ok);
  CHECK(noisy.rms_m > 2.0 * quiet.rms_m);
  CHECK(noisy.k_sd > 2.0 * quiet.k_sd);
  CHECK(noisy.k_neg_sd > 2.0 * quiet.k_neg_sd);
  CHECK(noisy.tau_sd > 2.0 * quiet.tau_sd);
  CHECK(noisy.delay_sd > 2.0 * quiet.delay_sd);
}

TEST_CASE("identify: a closed-loop record (P hold with small commands around the step pair)",
          "[identify]") {
  const bool asym = GENERATE(false, true);
  Truth truth{{0.013, asym ? 0.0104 : 0.0, 0.35, 0.12}, 1.2, 0.08};
  // A P controller holding 1.2 m, clipped to small commands, before and after the steps.
  const Law hold = [](double, double p) { return std::clamp(-40.0 * (p - 1.2), -6.0, 6.0); };
  const Record r = simulate(truth, step_pair(25.0, hold), 1e-3, 11);
  int small = 0;
  for (const CommandSample& c : r.commands) small += (c.u != 0.0 && std::abs(c.u) < 6.0);
  CHECK(small > 50);  // the record really carries the controller's own commands
  const AxisFit fit = fit_axis(r.commands, r.positions, asym ? FitOptions{} : symmetric());
  REQUIRE(fit.ok);
  CHECK(fit.model.k == Approx(truth.m.k).epsilon(0.05));
  CHECK(fit.model.k_neg == Approx(truth.m.k_neg).epsilon(0.05).margin(1e-12));
  CHECK(fit.model.tau_s == Approx(truth.m.tau_s).epsilon(0.05));
  CHECK(std::abs(fit.model.delay_s - truth.m.delay_s) < 0.010);
}

TEST_CASE("identify: one sign of commands fits one gain even when asymmetric is on", "[identify]") {
  Truth truth{{0.015, 0.0, 0.4, 0.1}, 0.0, 0.0};
  const Law up = [](double t, double) { return (t >= 2.0 && t < 3.5) ? 25.0 : 0.0; };
  const Record r = simulate(truth, up, 1e-3, 5);
  const AxisFit fit = fit_axis(r.commands, r.positions);
  REQUIRE(fit.ok);
  CHECK(fit.model.k_neg == 0.0);
  CHECK(fit.k_neg_sd == 0.0);
  CHECK(fit.model.k == Approx(0.015).epsilon(0.05));
  // Symmetric data fitted with two gains: both come out near k.
  const Record both = simulate(truth, step_pair(25.0), 1e-3, 5);
  const AxisFit two = fit_axis(both.commands, both.positions);
  REQUIRE(two.ok);
  CHECK(two.model.k_neg == Approx(0.015).epsilon(0.05));
}

TEST_CASE("identify: deterministic (the same record gives the same fit)", "[identify]") {
  Truth truth{{0.017, 0.014, 0.3, 0.08}, 0.2, 0.0};
  const Record r = simulate(truth, step_pair(22.0), 1e-3, 9);
  const AxisFit a = fit_axis(r.commands, r.positions), b = fit_axis(r.commands, r.positions);
  REQUIRE(a.ok);
  CHECK(a.model.k == b.model.k);
  CHECK(a.model.k_neg == b.model.k_neg);
  CHECK(a.model.tau_s == b.model.tau_s);
  CHECK(a.model.delay_s == b.model.delay_s);
  CHECK(a.tau_sd == b.tau_sd);
}

TEST_CASE("identify: records it cannot fit are refused with a reason", "[identify]") {
  Truth truth{{0.015, 0.0, 0.4, 0.1}, 0.0, 0.0};
  const Record good = simulate(truth, step_pair(25.0), 1e-3, 3);
  REQUIRE(fit_axis(good.commands, good.positions).ok);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto refused = [](const Record& r, const std::string& why, const FitOptions& o = {}) {
    const AxisFit fit = fit_axis(r.commands, r.positions, o);
    INFO("error: " << fit.error);
    CHECK_FALSE(fit.ok);
    CHECK(fit.error.find(why) != std::string::npos);
  };
  SECTION("too few measurements") {
    Record r = good;
    r.positions.resize(19);
    refused(r, "too few samples");
  }
  SECTION("a non-finite measurement") {
    Record r = good;
    r.positions[300].p = nan;
    refused(r, "non-finite measurement");
  }
  SECTION("a non-finite command") {
    Record r = good;
    r.commands[40].u = std::numeric_limits<double>::infinity();
    refused(r, "non-finite command");
  }
  SECTION("unsorted measurement times") {
    Record r = good;
    std::swap(r.positions[100], r.positions[101]);
    refused(r, "measurements not sorted");
  }
  SECTION("unsorted command times") {
    Record r = good;
    std::swap(r.commands[10], r.commands[11]);
    refused(r, "commands not sorted");
  }
  SECTION("commands all zero") {
    Record r = good;
    for (CommandSample& c : r.commands) c.u = 0.0;
    refused(r, "all zero");
  }
  SECTION("no commands") {
    Record r = good;
    r.commands.clear();
    refused(r, "no commands");
  }
  SECTION("singular normal equations: the only command acts after the last measurement") {
    Record r = good;
    for (CommandSample& c : r.commands) c.u = 0.0;
    r.commands.back() = {r.positions.back().t + 1.0, 25.0};
    refused(r, "singular");
  }
  SECTION("a bad search range") {
    FitOptions o;
    o.tau_min_s = 0.0;
    refused(good, "bad search range", o);
  }
}
