// The one clock of the house. Every pose capture time, tick deadline, log stamp, link timer and
// latency figure is CLOCK_MONOTONIC nanoseconds read here, so times from different threads and
// parts compare directly (skeind's and skein-sim's too: one machine, one monotonic clock).
// All functions are control-loop safe (clock_gettime is a vDSO call: no syscall, no lock).
#pragma once

#include <cstdint>
#include <ctime>

namespace skein::rt {

/// A clockid's time in ns (CLOCK_MONOTONIC unless told). Control-loop safe.
inline std::int64_t clock_ns(clockid_t id) noexcept {
  timespec ts{};
  ::clock_gettime(id, &ts);
  return std::int64_t{ts.tv_sec} * 1'000'000'000 + ts.tv_nsec;
}

/// CLOCK_MONOTONIC in ns. Control-loop safe.
inline std::int64_t mono_ns() noexcept {
  return clock_ns(CLOCK_MONOTONIC);
}

/// CLOCK_MONOTONIC in seconds (the clock of core's `t` arguments). Control-loop safe.
inline double mono_s() noexcept {
  return static_cast<double>(mono_ns()) * 1e-9;
}

/// A ns count as a timespec (for clock_nanosleep / futex timeouts). Control-loop safe.
inline timespec to_timespec(std::int64_t ns) noexcept {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(ns % 1'000'000'000);
  return ts;
}

}  // namespace skein::rt
