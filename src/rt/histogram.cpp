// Fixed-bin duration histogram (see histogram.hpp).
#include "skein/rt/histogram.hpp"

#include <algorithm>
#include <cmath>

namespace skein::rt {

void Histogram::add(std::int64_t ns) noexcept {
  if (ns < 0) ns = 0;
  const auto us = static_cast<std::size_t>(ns / 1000);
  ++bins_[std::min(us, kBins - 1)];
  ++count_;
  max_ns_ = std::max(max_ns_, ns);
}

double Histogram::percentile_us(double p) const noexcept {
  if (count_ == 0) return 0.0;
  const auto want = static_cast<std::uint64_t>(std::ceil(p * static_cast<double>(count_)));
  std::uint64_t acc = 0;
  for (std::size_t b = 0; b < kBins; ++b) {
    acc += bins_[b];
    if (acc >= want) return static_cast<double>(b + 1);
  }
  return static_cast<double>(kBins);
}

}  // namespace skein::rt
