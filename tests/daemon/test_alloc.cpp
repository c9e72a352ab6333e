// The control loop's step never allocates in steady state: global operator new/delete are
// replaced in this binary and count while `g_counting` is set, around the REAL ControlStep code
// (supervisor, formation law, PIDs, trajectories, status views, log records).
#include <catch2/catch.hpp>

#include <atomic>
#include <cstdlib>
#include <new>

#include "fake_lab.hpp"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocs{0};
void* counted(std::size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocs.fetch_add(1);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
}  // namespace

void* operator new(std::size_t n) {
  return counted(n);
}
void* operator new[](std::size_t n) {
  return counted(n);
}
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  try {
    return counted(n);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  try {
    return counted(n);
  } catch (...) {
    return nullptr;
  }
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}

namespace {
long steady_state_allocations(int drones, const char* trajectory) {
  skein::test::FakeLab lab(drones);
  REQUIRE(lab.request(skein::daemon::OpKind::start, "", trajectory).accepted);
  lab.run(12.0);
  REQUIRE(lab.step().supervisor().state() == skein::core::FleetState::flying);
  lab.tick();  // the vector of requests used by tick() is empty from here on
  g_allocs = 0;
  g_counting = true;
  for (int k = 0; k < 400; ++k) lab.tick();
  g_counting = false;
  return g_allocs.load();
}
}  // namespace

TEST_CASE("alloc: zero allocations over 400 steady-state ticks, 3 drones") {
  // sanity: the counter does count
  g_allocs = 0;
  g_counting = true;
  auto* probe = new int(3);
  g_counting = false;
  delete probe;
  REQUIRE(g_allocs.load() == 1);
  CHECK(steady_state_allocations(3, "circle") == 0);
  CHECK(steady_state_allocations(3, "hover") == 0);
}

TEST_CASE("alloc: zero allocations over 400 steady-state ticks, 10 drones") {
  CHECK(steady_state_allocations(10, "circle") == 0);
}
