// The loop section's interleaved comparison (bench/interleave.hpp): which ticks count, how
// cyclictest's runs pool, and the verdict (issue 18).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "skein/bench/interleave.hpp"

using namespace skein::bench;

namespace {
constexpr std::int64_t kMs = 1'000'000;

/// cyclictest -q -h output with the given bins, max and overflow.
std::string ct_out(const std::vector<std::pair<int, long>>& bins, int max, long overflow = 0) {
  std::string s = "# Histogram\n";
  for (const auto& [us, c] : bins) {
    char line[64];
    std::snprintf(line, sizeof line, "%06d %06ld\n", us, c);
    s += line;
  }
  s += "# Total: 000000010\n# Min Latencies: 00003\n# Avg Latencies: 00010\n";
  s += "# Max Latencies: " + std::to_string(max) + "\n";
  s += "# Histogram Overflows: " + std::to_string(overflow) + "\n";
  return s;
}
}  // namespace

TEST_CASE(
    "interleave: the loop's ticks inside cyclictest's runs or outside the window do not count") {
  // Ticks every 20 ms from 0; the window [10, 210) ms; cyclictest ran [50, 95) and [150, 165).
  std::vector<std::int64_t> wakes;
  std::vector<double> late;
  for (int k = 0; k < 12; ++k) {
    wakes.push_back(k * 20 * kMs);
    late.push_back(k);  // the tick's index as its lateness: which ones counted is visible
  }
  const std::vector<Span> ct{{50 * kMs, 95 * kMs}, {150 * kMs, 165 * kMs}};
  CHECK(lateness_outside(wakes, late, 10 * kMs, 210 * kMs, ct) ==
        std::vector<double>{1, 2, 5, 6, 7, 9, 10});
  // A run's begin counts as inside, its end as outside ([begin, end)).
  CHECK(lateness_outside(wakes, late, 0, 100 * kMs, {{20 * kMs, 60 * kMs}}) ==
        std::vector<double>{0, 3, 4});
  // No runs: the window's ticks.
  CHECK(lateness_outside(wakes, late, 0, 60 * kMs, {}) == std::vector<double>{0, 1, 2});
  // Unequal lengths: the shorter one rules.
  late.resize(3);
  CHECK(lateness_outside(wakes, late, 0, 1000 * kMs, {}).size() == 3);
}

TEST_CASE("interleave: cyclictest's output read back and its runs pooled bin by bin") {
  Histogram a, b;
  REQUIRE(parse_cyclictest(ct_out({{3, 5}, {4, 3}, {90, 2}}, 95), a));
  CHECK(a.samples() == 10);
  CHECK(a.max_us == 95);
  REQUIRE(parse_cyclictest(ct_out({{4, 6}, {7, 3}}, 8, 1), b));
  CHECK(b.samples() == 10);
  const Histogram p = pool({a, b});
  CHECK(p.samples() == 20);
  CHECK(p.overflow == 1);
  CHECK(p.max_us == 95);
  CHECK(p.bins == std::vector<std::pair<int, long>>{{3, 5}, {4, 9}, {7, 3}, {90, 2}});
  // Percentiles of the pool, not of either run: p50 is rank 10 (bin 4), p99 rank 20 (past the
  // bins: the overflow, so the max).
  CHECK(percentile_us(p, 0.5) == 4);
  CHECK(percentile_us(p, 0.9) == 90);  // rank 18: 5 + 9 + 3 = 17 < 18 <= 19
  CHECK(percentile_us(p, 0.99) == 95);
  CHECK(percentile_us(a, 0.99) == 90);
  CHECK(percentile_us(Histogram{}, 0.99) == -1);
  // No samples, or no max line (an error text): refused.
  Histogram e;
  CHECK_FALSE(parse_cyclictest("cyclictest: command not found\n", e));
  CHECK_FALSE(parse_cyclictest(ct_out({}, 5), e));
  CHECK_FALSE(parse_cyclictest("000003 000005\n", e));
  // A pool of nothing is empty.
  CHECK(pool({}).samples() == 0);
}

TEST_CASE(
    "interleave: the verdict is loop p99 <= 1.5 x cyclictest p99 and never passes a missing "
    "figure") {
  CHECK(judge_lateness(150, 100).pass);
  CHECK(judge_lateness(150, 100).ratio == Approx(1.5));
  CHECK_FALSE(judge_lateness(151, 100).pass);
  // A 0 us cyclictest p99 is taken as 1 us for the pass, the ratio is not a number.
  CHECK(judge_lateness(1.5, 0).pass);
  CHECK_FALSE(judge_lateness(2, 0).pass);
  CHECK(std::isnan(judge_lateness(2, 0).ratio));
  // cyclictest failed (NaN) or the loop has no figure: no pass, no ratio.
  CHECK_FALSE(judge_lateness(1, NAN).pass);
  CHECK(std::isnan(judge_lateness(1, NAN).ratio));
  CHECK_FALSE(judge_lateness(NAN, 100).pass);
  // Sweep: pass exactly when loop <= 1.5 x max(ct, 1).
  for (double ct : {0.0, 0.5, 1.0, 7.0, 100.0, 2500.0})
    for (double loop : {0.0, 1.0, 1.5, 10.0, 150.0, 151.0, 3750.0, 3751.0}) {
      INFO("loop " << loop << " ct " << ct);
      CHECK(judge_lateness(loop, ct).pass == (loop <= 1.5 * std::max(ct, 1.0)));
      if (ct > 0) CHECK(judge_lateness(loop, ct).ratio == Approx(loop / ct));
    }
}

TEST_CASE("interleave: slices cover the seconds asked at the loop's rate") {
  CHECK(slice_count(6, 1) == 6);
  CHECK(slice_count(6.5, 1) == 7);
  CHECK(slice_count(3, 1) == 3);
  CHECK(slice_count(0.2, 1) == 1);
  CHECK(slice_count(6, 0) == 1);
  CHECK(slice_loops(50, 1) == 50);
  CHECK(slice_loops(100, 1) == 100);
  CHECK(slice_loops(500, 0.5) == 250);
  CHECK(slice_loops(0, 1) == 1);
  CHECK(slice_loops(50, 0) == 1);
}
