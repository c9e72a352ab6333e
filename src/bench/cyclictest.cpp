#include "skein/bench/cyclictest.hpp"

#include <cmath>
#include <string>

#include "skein/bench/proc_stats.hpp"

namespace skein::bench {

bool cyclictest_run(double rate_hz, bool fifo, double seconds, int nice, long loops, Histogram& h,
                    std::string& why) {
  const long period_us = std::lround(1e6 / rate_hz);
  const std::string prefix = !fifo && nice != 0 ? "nice -n " + std::to_string(nice) + " " : "";
  const std::string length = loops > 0 ? " -l " + std::to_string(loops)
                                       : " -D " + std::to_string(static_cast<int>(seconds));
  const std::string cmd = prefix + "cyclictest -q" + length + " -i " + std::to_string(period_us) +
                          " -t1 -m -h 20000 " + (fifo ? "-p 80 --policy=fifo" : "--policy=other") +
                          " 2>&1";
  int st = 0;
  const std::string out = run_capture(cmd, st);
  if (st == 0 && parse_cyclictest(out, h)) return true;
  why = "cyclictest failed (status " + std::to_string(st) + "): " + out.substr(0, 300);
  return false;
}

nlohmann::json cyclictest_json(const Histogram& h) {
  return {{"p50", percentile_us(h, 0.5)},
          {"p99", percentile_us(h, 0.99)},
          {"max", h.max_us},
          {"samples", h.samples()}};
}

nlohmann::json cyclictest(double rate_hz, bool fifo, double seconds, int nice) {
  Histogram h;
  std::string why;
  if (!cyclictest_run(rate_hz, fifo, seconds, nice, 0, h, why)) return {{"error", why}};
  return cyclictest_json(h);
}

}  // namespace skein::bench
