// The formation-switch planner seen from the control loop: the loop hands a fixed-size
// core::PlanRequest to a Planner and polls for the core::PlanResult a few ms later, so the
// allocating assignment and transition planning (core/switch_plan.hpp) never run in the loop.
// ThreadPlanner: a worker thread behind two SPSC rings; InlinePlanner: synchronous, for tests.
#pragma once

#include <atomic>
#include <memory>
#include <thread>

#include "skein/core/switch_plan.hpp"
#include "skein/rt/spsc_ring.hpp"

namespace skein::daemon {

using core::plan_switch;
using core::PlanRequest;
using core::PlanResult;

class Planner {
 public:
  virtual ~Planner() = default;
  /// Control-loop safe in ThreadPlanner (an SPSC push). False if a plan is already queued.
  virtual bool submit(const PlanRequest& req) noexcept = 0;
  /// Control-loop safe in ThreadPlanner (an SPSC pop). True when a result was taken.
  virtual bool poll(PlanResult& out) noexcept = 0;
};

/// Plans synchronously inside submit() (allocates there): for tests and tools only.
class InlinePlanner final : public Planner {
 public:
  bool submit(const PlanRequest& req) noexcept override;
  bool poll(PlanResult& out) noexcept override;

 private:
  std::unique_ptr<PlanResult> result_ = std::make_unique<PlanResult>();
  bool ready_ = false;
};

/// Plans on its own worker thread (polls its input ring every 2 ms).
class ThreadPlanner final : public Planner {
 public:
  ThreadPlanner();
  ~ThreadPlanner() override;  // stops and joins
  bool submit(const PlanRequest& req) noexcept override;
  bool poll(PlanResult& out) noexcept override;

 private:
  rt::SpscRing<PlanRequest> in_{2};
  rt::SpscRing<PlanResult> out_{2};
  std::atomic<bool> stop_{false};
  std::thread worker_;
};

}  // namespace skein::daemon
