// Per-body rate and latency figures, written by a mocap receiver thread and read by anyone.
// Shared by every mocap backend (one implementation of the figures, so they mean the same).
#pragma once

#include <atomic>
#include <cstdint>
#include <string>

#include "skein/mocap/source.hpp"

namespace skein::mocap {

class BodyStatsAccumulator {
 public:
  /// Receiver thread only. receive_ns/capture_ns on CLOCK_MONOTONIC. Cheap, never allocates.
  void on_sample(std::int64_t receive_ns, std::int64_t capture_ns, bool valid) noexcept {
    if (!valid) {
      invalid_.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    samples_.fetch_add(1, std::memory_order_relaxed);
    const double lat_ms = capture_ns > 0 ? (receive_ns - capture_ns) * 1e-6 : 0.0;
    const double prev_rx = last_rx_ns_;
    last_rx_ns_ = static_cast<double>(receive_ns);
    // Exponentially weighted means over ~50 samples.
    constexpr double a = 0.02;
    if (prev_rx > 0 && receive_ns > prev_rx) {
      const double inst = 1e9 / (receive_ns - prev_rx);
      const double r = rate_hz_.load(std::memory_order_relaxed);
      rate_hz_.store(r == 0 ? inst : r + a * (inst - r), std::memory_order_relaxed);
    }
    const double l = latency_ms_.load(std::memory_order_relaxed);
    latency_ms_.store(l == 0 ? lat_ms : l + a * (lat_ms - l), std::memory_order_relaxed);
    if (lat_ms > max_latency_ms_.load(std::memory_order_relaxed))
      max_latency_ms_.store(lat_ms, std::memory_order_relaxed);
  }

  /// Any thread; allocates the name copy (not control-loop safe).
  BodyStats snapshot(const std::string& name) const {
    BodyStats s;
    s.name = name;
    s.samples = samples_.load(std::memory_order_relaxed);
    s.invalid = invalid_.load(std::memory_order_relaxed);
    s.rate_hz = rate_hz_.load(std::memory_order_relaxed);
    s.latency_ms = latency_ms_.load(std::memory_order_relaxed);
    s.max_latency_ms = max_latency_ms_.load(std::memory_order_relaxed);
    return s;
  }

 private:
  std::atomic<std::uint64_t> samples_{0};
  std::atomic<std::uint64_t> invalid_{0};
  std::atomic<double> rate_hz_{0};
  std::atomic<double> latency_ms_{0};
  std::atomic<double> max_latency_ms_{0};
  double last_rx_ns_ = 0;  // receiver thread only
};

}  // namespace skein::mocap
