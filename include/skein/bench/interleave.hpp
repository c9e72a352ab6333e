// The loop section's like-for-like comparison (issue 18: "Loop lateness p99 <= 1.5x
// cyclictest's at 50 and 100 Hz, SCHED_OTHER and SCHED_FIFO, in the same run"). The loop and
// cyclictest are sampled in alternating slices of the same window (the loop child flies
// throughout; cyclictest runs for `slice_s` every other slice, at the loop's rate, policy and
// nice), so a change of the machine's load (another tenant's build, the --load thread's
// placement) falls on both alike; each one's samples are pooled over its slices:
//   loop lateness: every tick whose wake-up lies in no cyclictest run [begin, end)
//                  (the run's fork/exec/mlockall inside it), within the window;
//   cyclictest:    the sum of its runs' histograms (1 us bins), percentiles by nearest rank.
// The verdict: ratio = loop p99 / cyclictest p99; pass when loop p99 <= 1.5 x max(cyclictest
// p99, 1 us) (a 0 us histogram bin does not fail a loop at 1 us).
// Pure (no clock, no process): the child runs the slices and hands their times and output here.
// Not control-loop safe (allocates; skein-bench's own code).
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace skein::bench {

/// A span of CLOCK_MONOTONIC time, [begin_ns, end_ns).
struct Span {
  std::int64_t begin_ns = 0, end_ns = 0;
};

/// The lateness of the ticks that woke inside [w0, w1) and in none of `excluded`, in order.
/// `wakes` and `late` are the loop's per-tick records (same length; a longer one is cut).
std::vector<double> lateness_outside(const std::vector<std::int64_t>& wakes,
                                     const std::vector<double>& late, std::int64_t w0,
                                     std::int64_t w1, const std::vector<Span>& excluded);

/// A cyclictest latency histogram: (us, count) bins, the samples past its last bin, its max.
struct Histogram {
  std::vector<std::pair<int, long>> bins;
  long overflow = 0;
  double max_us = -1;  // < 0: none read
  long samples() const noexcept;
};

/// cyclictest -q -h N's output (bin lines "us count", "# Max Latencies:", "# Histogram
/// Overflows:") into `h`. False when it holds no sample or no max (an error text, say).
bool parse_cyclictest(const std::string& out, Histogram& h);

/// The histograms summed bin by bin (overflows summed, the largest max).
Histogram pool(const std::vector<Histogram>& hs);

/// Nearest-rank percentile `p` (0..1] of `h`, us: the first bin whose running count reaches
/// ceil(p x samples); a rank past the bins (in the overflow) is the max. -1 when empty.
double percentile_us(const Histogram& h, double p);

/// The verdict above for loop p99 `loop_p99` and cyclictest p99 `ct_p99` (us). ratio is NaN when
/// ct_p99 <= 0 or either is not finite (NaN: no figure); pass is false when either is not finite.
struct Verdict {
  double ratio = 0;
  bool pass = false;
};
Verdict judge_lateness(double loop_p99, double ct_p99);

/// How many cyclictest slices of `slice_s` cover `seconds` of its samples (>= 1), and the loops
/// (-l) of one slice at `rate_hz` (>= 1).
int slice_count(double seconds, double slice_s);
long slice_loops(double rate_hz, double slice_s);

}  // namespace skein::bench
