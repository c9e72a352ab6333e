#include "skein/pidlab/metrics.hpp"

#include <algorithm>
#include <cmath>

namespace skein::pidlab {

double overshoot_pct(std::span<const double> y, double y0, double target) noexcept {
  const double step = target - y0;
  if (y.empty() || step == 0.0) return 0.0;
  const double dir = step > 0.0 ? 1.0 : -1.0;
  double worst = 0.0;
  for (double v : y) worst = std::max(worst, dir * (v - target));
  return 100.0 * worst / std::abs(step);
}

std::optional<double> rise_time(std::span<const double> t, std::span<const double> y, double y0,
                                double target, double lo, double hi) noexcept {
  const double step = target - y0;
  if (t.size() != y.size() || y.empty() || step == 0.0) return std::nullopt;
  const double dir = step > 0.0 ? 1.0 : -1.0;
  const double l = y0 + lo * step, h = y0 + hi * step;
  std::optional<double> t_lo;
  for (std::size_t i = 0; i < y.size(); ++i) {
    if (!t_lo && dir * (y[i] - l) >= 0.0) t_lo = t[i];
    if (t_lo && dir * (y[i] - h) >= 0.0) return t[i] - *t_lo;
  }
  return std::nullopt;
}

std::optional<double> settling_time(std::span<const double> t, std::span<const double> y,
                                    double t_start, double target, double band) noexcept {
  if (t.size() != y.size() || y.empty()) return std::nullopt;
  auto inside = [&](std::size_t i) { return std::abs(y[i] - target) <= band; };
  std::size_t i = y.size();
  while (i > 0 && inside(i - 1)) --i;
  if (i == y.size()) return std::nullopt;  // last sample outside: not settled
  return std::max(0.0, t[i] - t_start);
}

double iae(std::span<const double> t, std::span<const double> e) noexcept {
  if (t.size() != e.size() || t.size() < 2) return 0.0;
  double sum = 0.0;
  for (std::size_t i = 0; i + 1 < t.size(); ++i) sum += std::abs(e[i]) * (t[i + 1] - t[i]);
  return sum;
}

double max_abs(std::span<const double> x) noexcept {
  double m = 0.0;
  for (double v : x) m = std::max(m, std::abs(v));
  return m;
}

}  // namespace skein::pidlab
