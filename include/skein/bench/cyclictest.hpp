// The machine's floor beside the loop's figures: cyclictest run with the loop's period and
// policy, its histogram read back (bench/interleave.hpp: parse_cyclictest) as p50/p99/max (us)
// and the sample count, or {"error": ...}. A SCHED_OTHER run at `nice` != 0 runs under nice(1)
// -n `nice`, as the loop it is compared with (skein-bench --nice: loop.nice). Not control-loop
// safe.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "skein/bench/interleave.hpp"

namespace skein::bench {

/// One cyclictest run: `loops` samples (-l) when > 0, else `seconds` (-D), into `h`. False, with
/// why (its status and output), when it failed or printed no histogram.
bool cyclictest_run(double rate_hz, bool fifo, double seconds, int nice, long loops, Histogram& h,
                    std::string& why);

/// {"p50", "p99", "max", "samples"} of a (pooled) histogram.
nlohmann::json cyclictest_json(const Histogram& h);

/// One run of `seconds`, as JSON.
nlohmann::json cyclictest(double rate_hz, bool fifo, double seconds, int nice = 0);

}  // namespace skein::bench
