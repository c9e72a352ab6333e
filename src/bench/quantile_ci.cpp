// Percentile confidence intervals and the loop section's verdict (see quantile_ci.hpp).
#include "skein/bench/quantile_ci.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "skein/bench/stats.hpp"

namespace skein::bench {

RankInterval quantile_ranks(std::size_t n, double p, double confidence) {
  RankInterval r{0, n + 1};
  if (n == 0 || !(p > 0 && p < 1) || !(confidence > 0 && confidence < 1)) return r;
  const double half = (1.0 - confidence) / 2.0;
  const double nn = static_cast<double>(n);
  const double lp = std::log(p), lq = std::log1p(-p), lgn = std::lgamma(nn + 1);
  double cdf = 0;  // F(k - 1) at the top of iteration k
  for (std::size_t k = 1; k <= n; ++k) {
    const double j = static_cast<double>(k - 1);  // add P(B = k - 1): cdf = F(k - 1)
    cdf += std::exp(lgn - std::lgamma(j + 1) - std::lgamma(nn - j + 1) + j * lp + (nn - j) * lq);
    if (cdf <= half) r.lower = k;
    if (cdf >= 1.0 - half) {
      r.upper = k;
      break;
    }
  }
  return r;
}

namespace {

QuantileInterval from_ranks(std::size_t n, double p, double confidence, auto value_at) {
  QuantileInterval q;
  q.n = n;
  if (n == 0) return q;
  const RankInterval r = quantile_ranks(n, p, confidence);
  q.lower_bounded = r.lower >= 1;
  q.upper_bounded = r.upper <= n;
  q.lower = value_at(q.lower_bounded ? r.lower : 1, false);
  q.upper = value_at(q.upper_bounded ? r.upper : n, true);
  return q;
}

}  // namespace

QuantileInterval quantile_interval(std::vector<double> v, double p, double confidence) {
  std::sort(v.begin(), v.end());
  return from_ranks(v.size(), p, confidence, [&v](std::size_t rank, bool) { return v[rank - 1]; });
}

QuantileInterval quantile_interval(const Histogram& h, double p, double confidence) {
  const long total = h.samples();
  return from_ranks(static_cast<std::size_t>(std::max(0L, total)), p, confidence,
                    [&h](std::size_t rank, bool upper) {
                      long acc = 0;
                      for (const auto& [us, c] : h.bins) {
                        acc += c;
                        if (acc >= static_cast<long>(rank)) return static_cast<double>(us);
                      }
                      // In the overflow (above the last bin): the max above, the last bin below.
                      if (upper || h.bins.empty()) return h.max_us;
                      return static_cast<double>(h.bins.back().first);
                    });
}

RatioVerdict judge_ratio(const QuantileInterval& loop, const QuantileInterval& ct, double limit) {
  RatioVerdict v;
  const double inf = std::numeric_limits<double>::infinity();
  const bool have = loop.n > 0 && ct.n > 0;
  v.lower = have ? loop.lower / std::max(ct.upper, 1.0) : 0.0;
  v.upper =
      have && loop.upper_bounded && ct.lower_bounded ? loop.upper / std::max(ct.lower, 1.0) : inf;
  const bool lo_real = have && loop.lower_bounded && ct.upper_bounded;
  if (have && v.upper <= limit)
    v.verdict = "PASS";
  else if (lo_real && v.lower > limit)
    v.verdict = "FAIL";
  else
    v.verdict = "UNDECIDED";
  if (!lo_real && have) v.lower = 0.0;  // an open side bounds nothing
  return v;
}

nlohmann::json interval_json(const QuantileInterval& q, double confidence) {
  return {{"lower", r1(q.lower)},
          {"upper", r1(q.upper)},
          {"lower_bounded", q.lower_bounded},
          {"upper_bounded", q.upper_bounded},
          {"n", q.n},
          {"confidence", r2(confidence * 1000) / 1000}};
}

nlohmann::json ratio_json(const RatioVerdict& v, double confidence) {
  return {{"lower", r2(v.lower)},
          {"upper", std::isfinite(v.upper) ? nlohmann::json(r2(v.upper)) : nlohmann::json(nullptr)},
          {"verdict", v.verdict},
          {"confidence", confidence}};
}

}  // namespace skein::bench
