// The control loop's step never allocates in steady state: global operator new/delete are
// replaced in this binary (the counting allocator skein-bench uses, alloc_counter.hpp) and count
// around the REAL ControlStep code (supervisor, formation law, PIDs, trajectories, status views,
// log records).
#include <catch2/catch.hpp>

#include "cross_lab.hpp"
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

TEST_CASE("alloc: zero allocations over 400 steady-state ticks of a follower daemon") {
  // B's two drones follow a remote leader (dds.remote_leader) whose share is fresh every tick.
  auto cfg = skein::test::make_config(3);
  cfg->drones.erase(cfg->drones.begin());
  cfg->dds.enabled = true;
  cfg->dds.remote_leader = "uav1";
  skein::test::FakeLab lab(2, std::move(cfg));
  lab.drone(0).p = skein::core::Vec3(-1.5, 1.0, 0);
  lab.drone(1).p = skein::core::Vec3(-1.5, -2.0, 0);
  skein::core::RemoteLeaderSample share;
  share.fleet = skein::core::FleetState::taking_off;
  share.leader_tracked = true;
  share.flight = skein::core::FlightStatus::flying;
  share.position[2] = 0.0;
  lab.remote_leader = &share;
  const auto tick = [&] {
    share.receive_ns = static_cast<std::int64_t>((lab.t() + skein::test::FakeLab::kDt) * 1e9);
    share.position[2] = std::min(1.0, share.position[2] + 0.02);  // the leader climbs to 1 m
    if (share.position[2] >= 1.0) share.fleet = skein::core::FleetState::flying;
    ++share.seq;
    lab.tick();
  };
  for (int k = 0; k < 1000; ++k) tick();
  REQUIRE(lab.step().supervisor().state() == skein::core::FleetState::flying);
  alloc::start(alloc::this_tid());
  for (int k = 0; k < 400; ++k) tick();
  CHECK(alloc::stop() == 0);
}

TEST_CASE("alloc: zero allocations in both daemons over a formation switch across daemons") {
  // A's `formation wide` is planned off the loop (here the inline planner, in the request's
  // tick: not counted); then A's ack wait, go and switch, and B's hold, ack and switch.
  skein::test::cross::Lab lab;
  lab.fly();
  skein::daemon::OpRequest r;
  r.id = 77;
  r.kind = skein::daemon::OpKind::formation;
  skein::daemon::set_field(r.arg, "wide");
  lab.tick({r});
  lab.tick();  // the vector of requests used by tick() is empty from here on
  alloc::start(alloc::this_tid());
  for (int k = 0; k < 400; ++k) lab.tick();
  const long n = alloc::stop();
  bool accepted = false;
  for (const auto& rep : lab.a.replies) accepted = accepted || (rep.id == 77 && rep.accepted);
  CHECK(accepted);
  CHECK(std::string(lab.a.out().fleet.formation) == "wide");  // the switch was flown
  CHECK(n == 0);
}
