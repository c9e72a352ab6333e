// skein-bench's own background load (`--load N`, issue #18): N threads of the bench's parent
// process that spin (SCHED_OTHER, the policy the bench's main thread has) for as long as this
// object lives, so that a loaded run can be repeated on purpose instead of waiting for a busy
// machine. Each thread is named "bench-load". Not control-loop safe.
#pragma once

#include <atomic>
#include <thread>
#include <vector>

namespace skein::bench {

class BusyLoad {
 public:
  /// Starts `threads` spinning threads (0: none).
  explicit BusyLoad(int threads);
  ~BusyLoad();  // stops and joins them
  BusyLoad(const BusyLoad&) = delete;
  BusyLoad& operator=(const BusyLoad&) = delete;
  int threads() const noexcept { return static_cast<int>(threads_.size()); }

 private:
  std::atomic<bool> stop_{false};
  std::vector<std::thread> threads_;
};

}  // namespace skein::bench
