// rt::chain_priorities: the SCHED_FIFO priorities of the frame -> rc chain (issue #18);
// rt::set_nice.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <thread>

#include "skein/rt/realtime.hpp"

using skein::rt::chain_priorities;

TEST_CASE("chain priorities: the receiver above the loop, the asio thread below it") {
  const auto p = chain_priorities(50);
  CHECK(p.mocap == 51);
  CHECK(p.loop == 50);
  CHECK(p.io == 49);
}

TEST_CASE("chain priorities: clamped to the kernel's 1..99 at both ends") {
  const auto hi = chain_priorities(99);
  CHECK(hi.mocap == 99);
  CHECK(hi.loop == 99);
  CHECK(hi.io == 98);
  const auto lo = chain_priorities(1);
  CHECK(lo.mocap == 2);
  CHECK(lo.loop == 1);
  CHECK(lo.io == 1);
  const auto out = chain_priorities(200);  // the config refuses it; the function stays in range
  CHECK(out.loop == 99);
  CHECK(out.io == 98);
}

TEST_CASE("set_nice: a thread's own nice by its kernel id, out-of-range and no thread refused") {
  // Raising one's nice needs no privilege; a thread of its own so the test runner keeps its nice.
  int before = INT_MIN, after = INT_MIN, again = INT_MIN, bad_range = 0, bad_tid = 0;
  long published = 0;
  skein::rt::ThreadId id;
  CHECK(id.wait(0) == 0);  // nothing published yet
  std::thread t([&] {
    id.publish();
    const long self = skein::rt::this_thread_id();
    before = skein::rt::get_nice(self);
    const int e = skein::rt::set_nice(self, std::min(before + 3, 19));
    after = e == 0 ? skein::rt::get_nice(self) : INT_MIN;
    bad_range = skein::rt::set_nice(self, 20);
    again = skein::rt::get_nice(self);
  });
  published = id.wait();
  t.join();
  CHECK(published > 0);
  REQUIRE(before != INT_MIN);
  CHECK(after == std::min(before + 3, 19));
  CHECK(bad_range == EINVAL);
  CHECK(again == after);  // a refused value changes nothing
  bad_tid = skein::rt::set_nice(0, 0);
  CHECK(bad_tid == ESRCH);
  CHECK(skein::rt::get_nice(0) == INT_MIN);
}
