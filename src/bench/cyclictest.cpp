#include "skein/bench/cyclictest.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "skein/bench/proc_stats.hpp"

namespace skein::bench {

nlohmann::json cyclictest(double rate_hz, bool fifo, double seconds, int nice) {
  const int period_us = static_cast<int>(std::lround(1e6 / rate_hz));
  const std::string prefix = !fifo && nice != 0 ? "nice -n " + std::to_string(nice) + " " : "";
  const std::string cmd = prefix + "cyclictest -q -D " + std::to_string(static_cast<int>(seconds)) +
                          " -i " + std::to_string(period_us) + " -t1 -m -h 20000 " +
                          (fifo ? "-p 80 --policy=fifo" : "--policy=other") + " 2>&1";
  int st = 0;
  const std::string out = run_capture(cmd, st);
  std::vector<std::pair<int, long>> hist;
  double max = -1;
  long overflow = 0;
  std::istringstream in(out);
  std::string line;
  while (std::getline(in, line)) {
    int us = 0;
    long cnt = 0;
    if (line.size() > 7 && line[0] != '#' && std::sscanf(line.c_str(), "%d %ld", &us, &cnt) == 2)
      hist.emplace_back(us, cnt);
    else if (line.rfind("# Max Latencies:", 0) == 0)
      max = std::strtod(line.c_str() + 16, nullptr);
    else if (line.rfind("# Histogram Overflows:", 0) == 0)
      overflow = std::strtol(line.c_str() + 22, nullptr, 10);
  }
  long total = overflow;
  for (const auto& [us, c] : hist) total += c;
  if (st != 0 || total == 0 || max < 0)
    return {
        {"error", "cyclictest failed (status " + std::to_string(st) + "): " + out.substr(0, 300)}};
  auto pct = [&](double p) {
    const auto want = static_cast<long>(std::ceil(p * static_cast<double>(total)));
    long acc = 0;
    for (const auto& [us, c] : hist) {
      acc += c;
      if (acc >= want) return static_cast<double>(us);
    }
    return max;
  };
  return {{"p50", pct(0.5)}, {"p99", pct(0.99)}, {"max", max}, {"samples", total}};
}

}  // namespace skein::bench
