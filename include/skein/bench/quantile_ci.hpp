// A confidence interval for a sample's percentile, and the loop section's verdict from two of
// them (issue 18: "Loop lateness p99 <= 1.5x cyclictest's"). The p99 of ~300 ticks is their
// 3rd-largest value: one more late tick moves it a lot, so a single ratio flips between runs.
//
// Distribution-free (order statistics): of n independent samples, the number B that fall at or
// below the true p-quantile q is Binomial(n, p), and X(l) <= q < X(u) exactly when l <= B <= u-1:
//   P(X(l) <= q < X(u)) = F(u-1) - F(l-1),   F the Binomial(n, p) CDF, X(k) the k-th smallest.
// The interval takes the largest l with F(l-1) <= a/2 and the smallest u with F(u-1) >= 1 - a/2
// (a = 1 - confidence): coverage >= confidence. No such l (l < 1): the lower bound is open (the
// sample's minimum is reported with lower_bounded false); no such u (u > n: too few samples for
// the top of the distribution, e.g. the p99 of 300 samples at 95 %, where P(B = n) = 0.99^300 =
// 4.9 % > 2.5 %): the upper bound is open (upper_bounded false, the sample's max reported).
//
// The ratio loop/cyclictest: each p99 at confidence sqrt(c) (the two samples are independent,
// so both hold at once with probability >= c), the ratio between
//   lo = loop.lower / max(ct.upper, 1),   hi = loop.upper / max(ct.lower, 1)   (us; 1 us floor as
// judge_lateness), and the verdict
//   PASS       hi <= 1.5 (both bounds real): the loop's p99 is within 1.5x at confidence c;
//   FAIL       lo > 1.5 (both bounds real):  it is beyond 1.5x at confidence c;
//   UNDECIDED  otherwise: the interval spans 1.5 (or a bound is open): more ticks are needed.
// Pure. Not control-loop safe (allocates; skein-bench's own code).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "skein/bench/interleave.hpp"

namespace skein::bench {

/// The 1-based ranks [lower, upper] of the interval above for the p-quantile (0 < p < 1) of n
/// samples at `confidence` (0 < c < 1). lower = 0: open below; upper = n + 1: open above.
/// n = 0: {0, 1}.
struct RankInterval {
  std::size_t lower = 0, upper = 0;
};
RankInterval quantile_ranks(std::size_t n, double p, double confidence);

/// A percentile's interval in the sample's units. `*_bounded` false: that side is open (the
/// value is the sample's min or max, a bound only with less confidence than asked).
struct QuantileInterval {
  double lower = 0, upper = 0;
  bool lower_bounded = false, upper_bounded = false;
  std::size_t n = 0;
};

/// The interval for the p-quantile of `v` (any order). Empty v: n = 0, both open, 0.
QuantileInterval quantile_interval(std::vector<double> v, double p, double confidence);

/// The same for a cyclictest histogram (1 us bins; a rank in the overflow is the max, open).
QuantileInterval quantile_interval(const Histogram& h, double p, double confidence);

/// The ratio's interval and the verdict above.
struct RatioVerdict {
  double lower = 0, upper = 0;  // the ratio's bounds (upper inf when open)
  std::string verdict;          // "PASS", "FAIL" or "UNDECIDED"
};
RatioVerdict judge_ratio(const QuantileInterval& loop, const QuantileInterval& ct,
                         double limit = 1.5);

/// The loop section's confidence: the ratio's, and each p99's (sqrt: both hold at once).
inline constexpr double kRatioConfidence = 0.95;
inline constexpr double kRatioConfidenceEach = 0.9746794344808963;  // sqrt(0.95)

/// {"lower", "upper", "lower_bounded", "upper_bounded", "n", "confidence"} (one decimal).
nlohmann::json interval_json(const QuantileInterval& q, double confidence);
/// {"lower", "upper" (null when open), "verdict", "confidence"} (two decimals).
nlohmann::json ratio_json(const RatioVerdict& v, double confidence);

}  // namespace skein::bench
