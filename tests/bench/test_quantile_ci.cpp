// Percentile confidence intervals by order statistics and the loop section's three-way verdict
// (bench/quantile_ci.hpp, issue 18).
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "skein/bench/quantile_ci.hpp"

using namespace skein::bench;

namespace {

/// Binomial(n, p) CDF at k as 1 - P(B > k), the pmf by its recurrence down from
/// P(B = n) = p^n in long double (not quantile_ci's lgamma sum).
long double cdf(std::size_t n, double p, long k) {
  if (k < 0) return 0;
  const long nn = static_cast<long>(n);
  long double pmf = std::pow(static_cast<long double>(p), static_cast<long double>(nn));
  const long double ratio = static_cast<long double>(1 - p) / p;
  long double tail = 0;
  for (long j = nn; j > k; --j) {
    tail += pmf;
    pmf = pmf * static_cast<long double>(j) / static_cast<long double>(nn - j + 1) * ratio;
  }
  return 1 - tail;
}

}  // namespace

TEST_CASE("quantile_ranks: the order statistics of the tables") {
  // The median of 100 and of 20 samples at 95 %: ranks 40..61 and 6..15 (the standard tables).
  CHECK(quantile_ranks(100, 0.5, 0.95).lower == 40);
  CHECK(quantile_ranks(100, 0.5, 0.95).upper == 61);
  CHECK(quantile_ranks(20, 0.5, 0.95).lower == 6);
  CHECK(quantile_ranks(20, 0.5, 0.95).upper == 15);
  // The loop section's case: the p99 of 300 ticks. At 95 % the top is open (0.99^300 = 4.9 %
  // of samples have every value below the p99), at 90 % the max is the upper bound.
  CHECK(quantile_ranks(300, 0.99, 0.95).lower == 293);
  CHECK(quantile_ranks(300, 0.99, 0.95).upper == 301);
  CHECK(quantile_ranks(300, 0.99, 0.90).upper == 300);
  CHECK(quantile_ranks(1000, 0.99, 0.95).lower == 983);
  CHECK(quantile_ranks(1000, 0.99, 0.95).upper == 997);
  CHECK(quantile_ranks(3000, 0.99, 0.975).lower == 2957);
  CHECK(quantile_ranks(3000, 0.99, 0.975).upper == 2983);
  // Too few samples for a bound on either side; none at all.
  CHECK(quantile_ranks(5, 0.5, 0.95).lower == 0);
  CHECK(quantile_ranks(5, 0.5, 0.95).upper == 6);
  CHECK(quantile_ranks(0, 0.99, 0.95).lower == 0);
  CHECK(quantile_ranks(0, 0.99, 0.95).upper == 1);
}

TEST_CASE("quantile_ranks: coverage at least the confidence and the ranks the tightest, swept") {
  for (std::size_t n : {10u, 57u, 100u, 299u, 300u, 301u, 1000u, 2500u})
    for (double p : {0.5, 0.9, 0.99})
      for (double c : {0.8, 0.9, 0.95, 0.975}) {
        INFO("n " << n << " p " << p << " c " << c);
        const RankInterval r = quantile_ranks(n, p, c);
        const long double a2 = (1 - c) / 2;
        const long l = static_cast<long>(r.lower), u = static_cast<long>(r.upper);
        REQUIRE(r.lower <= n);
        REQUIRE(r.upper >= 1);
        REQUIRE(r.upper <= n + 1);
        REQUIRE(l < u);
        // Each side: its tail within a/2, and one rank tighter it would not be (1e-12 slack for
        // the two CDF computations' rounding).
        if (l >= 1) CHECK(cdf(n, p, l - 1) <= a2 + 1e-12);
        if (l + 1 <= static_cast<long>(n) && l + 1 < u) CHECK(cdf(n, p, l) > a2 - 1e-12);
        if (u <= static_cast<long>(n)) CHECK(cdf(n, p, u - 1) >= 1 - a2 - 1e-12);
        if (u - 1 > l && u - 1 >= 1) CHECK(cdf(n, p, u - 2) < 1 - a2 + 1e-12);
        if (l >= 1 && u <= static_cast<long>(n))
          CHECK(cdf(n, p, u - 1) - cdf(n, p, l - 1) >= c - 1e-12);
      }
}

TEST_CASE("quantile_interval: the ranks' values, from a sample and from a histogram alike") {
  std::vector<double> v;
  for (int k = 1000; k >= 1; --k) v.push_back(k);  // any order
  const QuantileInterval q = quantile_interval(v, 0.99, 0.95);
  CHECK(q.n == 1000);
  CHECK(q.lower == 983);
  CHECK(q.upper == 997);
  CHECK(q.lower_bounded);
  CHECK(q.upper_bounded);
  // 300 samples: the top open, the max reported.
  std::vector<double> w(v.begin() + 700, v.end());  // 300 .. 1
  const QuantileInterval o = quantile_interval(w, 0.99, 0.95);
  CHECK(o.lower == 293);
  CHECK(o.upper == 300);
  CHECK_FALSE(o.upper_bounded);
  CHECK(quantile_interval(std::vector<double>{}, 0.99, 0.95).n == 0);

  // The same 1000 values as a cyclictest histogram: 1 us bins of one sample each.
  Histogram h;
  for (int k = 1; k <= 1000; ++k) h.bins.emplace_back(k, 1);
  h.max_us = 1000;
  const QuantileInterval hq = quantile_interval(h, 0.99, 0.95);
  CHECK(hq.lower == q.lower);
  CHECK(hq.upper == q.upper);
  CHECK(hq.upper_bounded == q.upper_bounded);
  // The top 10 samples past the last bin (overflow): the upper rank in it reads the max, the
  // lower one (983) is still in the bins.
  Histogram ho;
  for (int k = 1; k <= 990; ++k) ho.bins.emplace_back(k, 1);
  ho.overflow = 10;
  ho.max_us = 5000;
  const QuantileInterval oq = quantile_interval(ho, 0.99, 0.95);
  CHECK(oq.lower == 983);
  CHECK(oq.upper == 5000);
}

TEST_CASE("quantile_interval: covers the true p99 in at least 95 % of samples (fixed seed)") {
  // Exponential samples (mean 100 us): the true p99 is 100 ln 100. 2000 samples of 1000.
  std::mt19937_64 rng(12345);
  const double q99 = 100.0 * std::log(100.0);
  int covered = 0, trials = 2000;
  for (int t = 0; t < trials; ++t) {
    std::vector<double> v(1000);
    for (double& x : v) x = -100.0 * std::log((static_cast<double>(rng() >> 11) + 0.5) * 0x1p-53);
    const QuantileInterval q = quantile_interval(v, 0.99, 0.95);
    if (q.lower <= q99 && q99 <= q.upper) ++covered;
  }
  // Binomial(2000, >= 0.95): below 93.5 % is > 3 standard deviations off.
  CHECK(covered >= static_cast<int>(0.935 * trials));
}

TEST_CASE("judge_ratio: PASS or FAIL or UNDECIDED by the ratio's interval against 1.5") {
  auto iv = [](double lo, double hi, bool lb = true, bool ub = true) {
    QuantileInterval q;
    q.lower = lo, q.upper = hi, q.lower_bounded = lb, q.upper_bounded = ub, q.n = 1000;
    return q;
  };
  const QuantileInterval ct = iv(90, 110);
  CHECK(judge_ratio(iv(100, 130), ct).verdict == "PASS");       // hi 130/90 = 1.44
  CHECK(judge_ratio(iv(100, 135), ct).verdict == "PASS");       // hi 1.5 exactly
  CHECK(judge_ratio(iv(100, 136), ct).verdict == "UNDECIDED");  // hi 1.51, lo 0.91
  CHECK(judge_ratio(iv(170, 300), ct).verdict == "FAIL");       // lo 170/110 = 1.55
  CHECK(judge_ratio(iv(165, 300), ct).verdict == "UNDECIDED");  // lo 1.5 exactly: not beyond
  const RatioVerdict r = judge_ratio(iv(100, 130), ct);
  CHECK(r.lower == Approx(100.0 / 110));
  CHECK(r.upper == Approx(130.0 / 90));
  // An open side bounds nothing: a loop whose p99 interval is open above is never PASS, a
  // cyclictest open above never lets the loop FAIL.
  CHECK(judge_ratio(iv(100, 110, true, false), ct).verdict == "UNDECIDED");
  CHECK(std::isinf(judge_ratio(iv(100, 110, true, false), ct).upper));
  CHECK(judge_ratio(iv(500, 600), iv(90, 110, true, false)).verdict == "UNDECIDED");
  CHECK(judge_ratio(iv(500, 600), iv(90, 110, false, true)).verdict == "FAIL");
  // The 1 us floor of judge_lateness: cyclictest at 0 us does not fail a loop at 1 us.
  CHECK(judge_ratio(iv(1, 1), iv(0, 0)).verdict == "PASS");
  // No samples: undecided.
  CHECK(judge_ratio(QuantileInterval{}, ct).verdict == "UNDECIDED");
}
