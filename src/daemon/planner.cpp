// The switch planners (see planner.hpp).
#include "skein/daemon/planner.hpp"
#include "skein/rt/realtime.hpp"

#include <time.h>

namespace skein::daemon {

namespace {
void sleep_2ms() noexcept {
  timespec ts{0, 2'000'000};
  nanosleep(&ts, nullptr);
}
}  // namespace

bool InlinePlanner::submit(const PlanRequest& req) noexcept {
  if (ready_) return false;
  *result_ = plan_switch(req);
  ready_ = true;
  return true;
}

bool InlinePlanner::poll(PlanResult& out) noexcept {
  if (!ready_) return false;
  out = *result_;
  ready_ = false;
  return true;
}

ThreadPlanner::ThreadPlanner() {
  worker_ = std::thread([this] {
    auto req = std::make_unique<PlanRequest>();
    auto res = std::make_unique<PlanResult>();
    while (!stop_.load(std::memory_order_acquire)) {
      if (in_.pop(*req)) {
        *res = plan_switch(*req);
        while (!out_.push(*res) && !stop_.load(std::memory_order_acquire)) sleep_2ms();
      } else {
        sleep_2ms();
      }
    }
  });
  rt::set_thread_name(worker_.native_handle(), "skein-plan");
}

ThreadPlanner::~ThreadPlanner() {
  stop_.store(true, std::memory_order_release);
  if (worker_.joinable()) worker_.join();
}

bool ThreadPlanner::submit(const PlanRequest& req) noexcept {
  return in_.push(req);
}
bool ThreadPlanner::poll(PlanResult& out) noexcept {
  return out_.pop(out);
}

}  // namespace skein::daemon
