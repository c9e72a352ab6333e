// A fixed-bin histogram of durations (1 us bins up to 20 ms, one overflow bin): the control
// loop's lateness and compute-time p99 without allocating per sample.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace skein::rt {

class Histogram {
 public:
  static constexpr std::size_t kBins = 20001;
  Histogram() : bins_(kBins, 0) {}  // allocates: construct outside the loop
  /// One duration (ns; negative counts as 0). Control-loop safe.
  void add(std::int64_t ns) noexcept;
  /// The smallest bin upper edge (us) below which fraction p of the samples lie. O(bins).
  /// Control-loop safe.
  double percentile_us(double p) const noexcept;
  std::uint64_t count() const noexcept { return count_; }
  double max_us() const noexcept { return static_cast<double>(max_ns_) / 1000.0; }

 private:
  std::vector<std::uint32_t> bins_;
  std::uint64_t count_ = 0;
  std::int64_t max_ns_ = 0;
};

}  // namespace skein::rt
