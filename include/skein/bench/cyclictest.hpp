// The machine's floor beside the loop's figures: cyclictest run with the loop's period and
// policy, its histogram read back as p50/p99/max (us) and the sample count, or {"error": ...}.
// A SCHED_OTHER run at `nice` != 0 runs under nice(1) -n `nice`, as the loop it is compared with
// (skein-bench --nice: loop.nice). Not control-loop safe.
#pragma once

#include <nlohmann/json.hpp>

namespace skein::bench {

nlohmann::json cyclictest(double rate_hz, bool fifo, double seconds, int nice = 0);

}  // namespace skein::bench
