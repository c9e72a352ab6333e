// The outside observer of a fleet run: an AF_PACKET socket on `lo` (root only) with kernel
// receive timestamps, on a thread of its own, recording when every NatNet frame from the lab's
// mocap server and every "rc" datagram to a drone crossed the loopback. Not control-loop safe.
#pragma once

#include <netinet/in.h>

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <string>
#include <thread>
#include <vector>

namespace skein::bench {

class Sniffer {
 public:
  struct Rc {
    std::int64_t t_ns;  // CLOCK_REALTIME
    int drone;
  };
  Sniffer() = default;
  Sniffer(const Sniffer&) = delete;
  Sniffer& operator=(const Sniffer&) = delete;
  /// Opens the socket and starts the thread; false with the reason (e.g. not root).
  bool open(std::string& why);
  ~Sniffer();
  /// Records only while on (the measured window).
  void record(bool on) { recording_.store(on, std::memory_order_release); }
  /// Stop, then read.
  void stop();
  const std::vector<std::int64_t>& frames() const { return frames_; }
  const std::vector<Rc>& rc() const { return rc_; }
  std::uint64_t kernel_drops() const;

 private:
  void run();
  void classify(const std::uint8_t* b, std::size_t n, std::int64_t t);

  int fd_ = -1;
  in_addr server_{};
  std::atomic<bool> stop_{false}, recording_{false};
  std::vector<std::int64_t> frames_;
  std::vector<Rc> rc_;
  std::thread thread_;
};

}  // namespace skein::bench
