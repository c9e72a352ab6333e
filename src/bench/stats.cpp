#include "skein/bench/stats.hpp"

#include <algorithm>
#include <cmath>

namespace skein::bench {

Stats stats_of(std::vector<double> v) {
  Stats s;
  s.n = v.size();
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  auto rank = [&](double p) {
    const auto k = static_cast<std::size_t>(std::ceil(p * static_cast<double>(v.size())));
    return v[std::min(v.size() - 1, k == 0 ? 0 : k - 1)];
  };
  s.p50 = rank(0.50);
  s.p99 = rank(0.99);
  s.max = v.back();
  double sum = 0;
  for (double x : v) sum += x;
  s.mean = sum / static_cast<double>(v.size());
  return s;
}

double r1(double x) {
  return std::round(x * 10.0) / 10.0;
}

nlohmann::json stats_json(const Stats& s) {
  return {
      {"p50", r1(s.p50)}, {"p99", r1(s.p99)}, {"max", r1(s.max)}, {"mean", r1(s.mean)}, {"n", s.n}};
}

std::string first_line(const std::string& s) {
  return s.substr(0, s.find('\n'));
}

std::int64_t latest_before(const std::vector<std::int64_t>& v, std::int64_t t) {
  auto it = std::upper_bound(v.begin(), v.end(), t);
  return it == v.begin() ? -1 : *(it - 1);
}

}  // namespace skein::bench
