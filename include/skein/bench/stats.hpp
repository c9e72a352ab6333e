// skein-bench's arithmetic: nearest-rank percentiles of a sample, the JSON of a sample's figures,
// one-decimal rounding, and small helpers shared by the fleet run and the report. Pure.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace skein::bench {

struct Stats {
  std::size_t n = 0;
  double p50 = 0, p99 = 0, max = 0, mean = 0;
};

/// Nearest-rank percentiles.
Stats stats_of(std::vector<double> v);

/// x rounded to one decimal.
double r1(double x);
/// x rounded to two decimals (the nearest double to it, so that the JSON prints it short).
double r2(double x);

/// {"p50", "p99", "max", "mean"} (one decimal) and "n".
nlohmann::json stats_json(const Stats& s);

/// The text up to its first newline.
std::string first_line(const std::string& s);

/// The latest value in sorted `v` that is <= t, or -1.
std::int64_t latest_before(const std::vector<std::int64_t>& v, std::int64_t t);

/// skein-bench --pin: "loop=1,io=0" (either part may be left out, each at most once; -1 = not
/// pinned) into the two CPUs. False, with why, for anything else. Whether the CPUs exist is the
/// config's rule (loop.cpu, io.cpu), checked where the lab config is loaded.
bool parse_pin(const std::string& s, int& loop_cpu, int& io_cpu, std::string& why);

}  // namespace skein::bench
