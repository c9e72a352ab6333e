#include "skein/bench/busy_load.hpp"

#include "skein/rt/realtime.hpp"

namespace skein::bench {

BusyLoad::BusyLoad(int threads) {
  for (int k = 0; k < threads; ++k) {
    threads_.emplace_back([this] {
      volatile unsigned long spins = 0;
      while (!stop_.load(std::memory_order_relaxed)) spins = spins + 1;
    });
    rt::set_thread_name(threads_.back().native_handle(), "bench-load");
  }
}

BusyLoad::~BusyLoad() {
  stop_.store(true, std::memory_order_relaxed);
  for (auto& t : threads_) t.join();
}

}  // namespace skein::bench
