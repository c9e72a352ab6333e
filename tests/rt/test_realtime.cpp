// rt::chain_priorities: the SCHED_FIFO priorities of the frame -> rc chain (issue #18).
#include <catch2/catch.hpp>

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
