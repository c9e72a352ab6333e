// The loop section's interleaved comparison (see interleave.hpp).
#include "skein/bench/interleave.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <sstream>

namespace skein::bench {

std::vector<double> lateness_outside(const std::vector<std::int64_t>& wakes,
                                     const std::vector<double>& late, std::int64_t w0,
                                     std::int64_t w1, const std::vector<Span>& excluded) {
  std::vector<double> out;
  const std::size_t n = std::min(wakes.size(), late.size());
  for (std::size_t i = 0; i < n; ++i) {
    const std::int64_t t = wakes[i];
    if (t < w0 || t >= w1) continue;
    bool in = false;
    for (const Span& s : excluded) in = in || (t >= s.begin_ns && t < s.end_ns);
    if (!in) out.push_back(late[i]);
  }
  return out;
}

long Histogram::samples() const noexcept {
  long total = overflow;
  for (const auto& b : bins) total += b.second;
  return total;
}

bool parse_cyclictest(const std::string& out, Histogram& h) {
  h = Histogram{};
  std::istringstream in(out);
  std::string line;
  while (std::getline(in, line)) {
    int us = 0;
    long cnt = 0;
    if (line.size() > 7 && line[0] != '#' && std::sscanf(line.c_str(), "%d %ld", &us, &cnt) == 2)
      h.bins.emplace_back(us, cnt);
    else if (line.rfind("# Max Latencies:", 0) == 0)
      h.max_us = std::strtod(line.c_str() + 16, nullptr);
    else if (line.rfind("# Histogram Overflows:", 0) == 0)
      h.overflow = std::strtol(line.c_str() + 22, nullptr, 10);
  }
  return h.samples() > 0 && h.max_us >= 0;
}

Histogram pool(const std::vector<Histogram>& hs) {
  std::map<int, long> bins;
  Histogram p;
  for (const Histogram& h : hs) {
    for (const auto& [us, c] : h.bins) bins[us] += c;
    p.overflow += h.overflow;
    p.max_us = std::max(p.max_us, h.max_us);
  }
  p.bins.assign(bins.begin(), bins.end());
  return p;
}

double percentile_us(const Histogram& h, double p) {
  const long total = h.samples();
  if (total <= 0) return -1;
  const auto want = std::max(1L, static_cast<long>(std::ceil(p * static_cast<double>(total))));
  long acc = 0;
  for (const auto& [us, c] : h.bins) {
    acc += c;
    if (acc >= want) return static_cast<double>(us);
  }
  return h.max_us;
}

Verdict judge_lateness(double loop_p99, double ct_p99) {
  Verdict v;
  const bool finite = std::isfinite(loop_p99) && std::isfinite(ct_p99);
  v.ratio = finite && ct_p99 > 0 ? loop_p99 / ct_p99 : NAN;
  v.pass = finite && loop_p99 <= 1.5 * std::max(ct_p99, 1.0);
  return v;
}

int slice_count(double seconds, double slice_s) {
  if (!(slice_s > 0) || !(seconds > 0)) return 1;
  return std::max(1, static_cast<int>(std::ceil(seconds / slice_s - 1e-9)));
}

long slice_loops(double rate_hz, double slice_s) {
  if (!(rate_hz > 0) || !(slice_s > 0)) return 1;
  return std::max(1L, std::lround(rate_hz * slice_s));
}

}  // namespace skein::bench
