// The control loop's step never allocates in steady state: global operator new/delete are
// replaced in this binary (the counting allocator skein-bench uses, alloc_counter.hpp) and count
// around the REAL ControlStep code (supervisor, formation law, PIDs, trajectories, status views,
// log records).
#include <catch2/catch.hpp>

#include "fake_lab.hpp"
#include "skein/bench/alloc_counter.hpp"

namespace alloc = skein::bench::alloc;

namespace {
long steady_state_allocations(int drones, const char* trajectory) {
  auto cfg = skein::test::make_config(drones);
  cfg->dds.enabled = true;  // "external": the leader flies the reference (a fresh one each tick)
  skein::test::FakeLab lab(drones, std::move(cfg));
  lab.reference.x = 0.5;
  lab.reference.z = 1.0;
  lab.fresh_reference = true;
  REQUIRE(lab.request(skein::daemon::OpKind::start, "", trajectory).accepted);
  lab.run(12.0);
  REQUIRE(lab.step().supervisor().state() == skein::core::FleetState::flying);
  lab.tick();  // the vector of requests used by tick() is empty from here on
  alloc::start(alloc::this_tid());
  for (int k = 0; k < 400; ++k) lab.tick();
  return alloc::stop();
}
}  // namespace

TEST_CASE("alloc: zero allocations over 400 steady-state ticks, 3 drones") {
  // sanity: the counter does count
  alloc::start(alloc::this_tid());
  auto* probe = new int(3);
  const long counted = alloc::stop();
  delete probe;
  REQUIRE(counted == 1);
  CHECK(steady_state_allocations(3, "circle") == 0);
  CHECK(steady_state_allocations(3, "hover") == 0);
  CHECK(steady_state_allocations(3, "external") == 0);
}

TEST_CASE("alloc: zero allocations over 400 steady-state ticks, 10 drones") {
  CHECK(steady_state_allocations(10, "circle") == 0);
}
