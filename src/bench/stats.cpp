#include "skein/bench/stats.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>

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

double r2(double x) {
  return std::round(x * 100) / 100;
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

bool parse_pin(const std::string& s, int& loop_cpu, int& io_cpu, std::string& why) {
  loop_cpu = io_cpu = -1;
  bool seen_loop = false, seen_io = false;
  std::size_t at = 0;
  while (at <= s.size()) {
    const std::size_t end = std::min(s.find(',', at), s.size());
    const std::string part = s.substr(at, end - at);
    const auto eq = part.find('=');
    const std::string key = part.substr(0, eq),
                      val = eq == std::string::npos ? "" : part.substr(eq + 1);
    char* stop = nullptr;
    const long cpu = val.empty() ? 0 : std::strtol(val.c_str(), &stop, 10);
    if (eq == std::string::npos || val.empty() || *stop != '\0' || cpu < -1 || cpu > 4095) {
      why = "--pin: expected loop=CPU,io=CPU (CPU a number >= -1), got '" + part + "'";
      return false;
    }
    if (key != "loop" && key != "io") {
      why = "--pin: '" + key + "' is not loop or io";
      return false;
    }
    bool& seen = key == "loop" ? seen_loop : seen_io;
    if (seen) {
      why = "--pin: " + key + " given twice";
      return false;
    }
    seen = true;
    (key == "loop" ? loop_cpu : io_cpu) = static_cast<int>(cpu);
    at = end + 1;
  }
  return true;
}

}  // namespace skein::bench
