// Step metrics on synthetic series whose answers follow from their construction.
#include <catch2/catch.hpp>
#include <vector>

#include "skein/pidlab/metrics.hpp"
#include "skein/pidlab/plant.hpp"

using namespace skein::pidlab;

namespace {
std::vector<double> times(int n, double dt) {
  std::vector<double> t(n);
  for (int i = 0; i < n; ++i) t[i] = i * dt;
  return t;
}
}  // namespace

TEST_CASE("metrics: overshoot is the peak beyond the target in % of the step", "[metrics]") {
  const std::vector<double> up{0, 500, 1000, 1100, 1050, 1000};
  CHECK(overshoot_pct(up, 0.0, 1000.0) == Approx(10.0));
  const std::vector<double> shifted{200, 700, 1040, 1000};  // step 800, peak +40 = 5 %
  CHECK(overshoot_pct(shifted, 200.0, 1000.0) == Approx(5.0));
  const std::vector<double> down{1000, 400, -20, 0};  // downward step 1000 -> 0, 20 below
  CHECK(overshoot_pct(down, 1000.0, 0.0) == Approx(2.0));
  const std::vector<double> none{0, 300, 900, 990};
  CHECK(overshoot_pct(none, 0.0, 1000.0) == 0.0);
  CHECK(overshoot_pct({}, 0.0, 1000.0) == 0.0);
  CHECK(overshoot_pct(up, 5.0, 5.0) == 0.0);  // zero step
}

TEST_CASE("metrics: rise time 10->90 % on a ramp, nullopt when 90 % is never reached",
          "[metrics]") {
  const auto t = times(201, 0.001);
  std::vector<double> y(t.size());
  for (std::size_t i = 0; i < y.size(); ++i) y[i] = 10.0 * static_cast<double>(i);  // 10/ms
  // 100 at 10 ms, 900 at 90 ms (sample resolution 1 ms).
  CHECK(rise_time(t, y, 0.0, 1000.0).value() == Approx(0.080).margin(0.0011));
  CHECK(rise_time(t, y, 0.0, 2000.0).value() == Approx(0.160).margin(0.0011));
  CHECK_FALSE(rise_time(t, y, 0.0, 3000.0).has_value());  // 90 % = 2700 never reached
  std::vector<double> shorter(y.begin(), y.end() - 1);
  CHECK_FALSE(rise_time(t, shorter, 0.0, 1000.0).has_value());  // size mismatch
  // Downward step 2000 -> 0 on the reversed ramp.
  std::vector<double> d(t.size());
  for (std::size_t i = 0; i < d.size(); ++i) d[i] = 2000.0 - 10.0 * static_cast<double>(i);
  CHECK(rise_time(t, d, 2000.0, 0.0).value() == Approx(0.160).margin(0.0011));
}

TEST_CASE("metrics: settling time is the last entry into the band that is never left",
          "[metrics]") {
  const std::vector<double> t{0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6};
  const std::vector<double> y{0, 990, 1030, 1010, 995, 1001, 999};
  // Band 20: 990 is inside at 0.1, 1030 leaves at 0.2, back inside from 0.3 for good.
  CHECK(settling_time(t, y, 0.0, 1000.0, 20.0).value() == Approx(0.3));
  CHECK(settling_time(t, y, 0.1, 1000.0, 20.0).value() == Approx(0.2));  // measured from t_start
  CHECK(settling_time(t, y, 0.0, 1000.0, 50.0).value() == Approx(0.1));
  const std::vector<double> late{0, 990, 1000, 1000, 1000, 1000, 1030};
  CHECK_FALSE(settling_time(t, late, 0.0, 1000.0, 20.0).has_value());  // leaves at the end
  CHECK_FALSE(settling_time({}, {}, 0.0, 1000.0, 20.0).has_value());
}

TEST_CASE("metrics: IAE integrates |e| with each sample held until the next", "[metrics]") {
  const auto t = times(1001, 0.001);
  std::vector<double> e(t.size(), -2.0);
  CHECK(iae(t, e) == Approx(2.0));  // |-2| over 1 s
  for (std::size_t i = 500; i < e.size(); ++i) e[i] = 0.0;
  CHECK(iae(t, e) == Approx(1.0));
  CHECK(iae(t, std::vector<double>(3, 1.0)) == 0.0);  // mismatched sizes
  CHECK(max_abs(std::vector<double>{1.0, -7.0, 3.0}) == 7.0);
}

TEST_CASE("plant: input saturates before it acts and each law matches its closed form", "[plant]") {
  for (PlantKind k : kAllPlants) {
    const Plant p = default_plant(k);
    PlantState a, b;
    for (int i = 0; i < 100; ++i) {
      plant_step(p, a, p.u_max, 0.001);
      plant_step(p, b, 10.0 * p.u_max, 0.001);  // beyond the limit: same as u_max
    }
    CHECK(a.y == Approx(b.y));
    CHECK(a.y > 0.0);
    REQUIRE(plant_kind_from_string(to_string(k)) == k);
  }
  CHECK_FALSE(plant_kind_from_string("second_order").has_value());
  // integrator: y = gain * u * t
  Plant ip = default_plant(PlantKind::integrator);
  PlantState is;
  for (int i = 0; i < 1000; ++i) plant_step(ip, is, 10.0, 0.001);
  CHECK(is.y == Approx(ip.gain * 10.0 * 1.0));
  // first_order: y = gain*u*(1 - exp(-t/tau))
  Plant fp = default_plant(PlantKind::first_order);
  PlantState fs;
  for (int i = 0; i < 500; ++i) plant_step(fp, fs, 10.0, 0.001);
  CHECK(fs.y == Approx(fp.gain * 10.0 * (1.0 - std::exp(-0.5 / fp.tau_s))));
  // lag_integrator: v = g u (1 - e^{-t/tau}), y = g u (t - tau (1 - e^{-t/tau}))
  Plant lp = default_plant(PlantKind::lag_integrator);
  PlantState ls;
  for (int i = 0; i < 300; ++i) plant_step(lp, ls, 10.0, 0.001);
  const double gu = lp.gain * 10.0, tt = 0.3, ex = std::exp(-tt / lp.tau_s);
  CHECK(ls.v == Approx(gu * (1.0 - ex)));
  CHECK(ls.y == Approx(gu * (tt - lp.tau_s * (1.0 - ex))).epsilon(1e-4));
}
