// Step-response metrics computed from a sampled time series (pure functions, tested on
// synthetic series). Times are in seconds; t must be increasing and as long as the signal.
// A metric that is not reached inside the given series is nullopt (JSON null), never a guess.
#pragma once

#include <optional>
#include <span>

namespace skein::pidlab {

/// Peak overshoot in % of the step size |target - y0|: 100 * max(0, peak beyond target) / step.
/// The step direction (up or down) is taken from target - y0. 0 for an empty series or a zero step.
double overshoot_pct(std::span<const double> y, double y0, double target) noexcept;

/// Rise time from y0 + lo*(target - y0) to y0 + hi*(target - y0) (default 10 -> 90 %): the first
/// sample at or beyond each level. nullopt if the hi level is never reached or sizes mismatch.
std::optional<double> rise_time(std::span<const double> t, std::span<const double> y, double y0,
                                double target, double lo = 0.1, double hi = 0.9) noexcept;

/// Settling time: from t_start until the first sample after which every remaining sample of the
/// series satisfies |y - target| <= band. nullopt if the last sample is outside the band (not
/// settled within the series), if the series is empty or sizes mismatch.
std::optional<double> settling_time(std::span<const double> t, std::span<const double> y,
                                    double t_start, double target, double band) noexcept;

/// Integral of |e| dt (rectangle rule: each sample held until the next; the last one adds
/// nothing). 0 for fewer than two samples or mismatched sizes.
double iae(std::span<const double> t, std::span<const double> e) noexcept;

/// Largest |x| in the series (0 when empty).
double max_abs(std::span<const double> x) noexcept;

}  // namespace skein::pidlab
