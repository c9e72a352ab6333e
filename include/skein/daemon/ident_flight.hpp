// The identification flight, loop side (skeinctl identify): it flies core/ident_plan.hpp's
// schedule inside ControlStep and records every tick of every segment, then hands the record to
// the IdentWorker (daemon/ident_worker.hpp), which fits core/identify.hpp off the loop and
// writes the calibration file.
//
// Per tick, for the drone under test (ControlStep::control calls in this order):
//   target()     its set-point: the point and yaw where its segment began (a hold), whatever
//                its mode (track, form or hold: the supervisor's decisions stand; any other mode
//                aborts the flight)
//   override()   after the law: the axis under test driven open-loop with the schedule's stick,
//                that axis's PID state cleared (it restarts cleanly when the hold resumes)
//   record()     the command sent on the axis (tick time) and the position measured along it
//                (capture time): body forward/left of the segment's start yaw for x/y, z, and
//                the yaw unwrapped from the segment's start
// Every buffer is sized at construction; nothing here allocates, locks or blocks after it.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "skein/core/formation_law.hpp"
#include "skein/core/ident_plan.hpp"
#include "skein/core/setpoint.hpp"
#include "skein/core/supervisor.hpp"
#include "skein/tello/fleet_io.hpp"

namespace skein::daemon {

/// One tick of a segment: the command sent (law axis units) and the measurement along the axis.
struct IdentSample {
  double t_cmd = 0.0;
  double u = 0.0;
  double t_meas = 0.0;
  double p = 0.0;
};

/// One flight's recording. The loop fills it; after the flight it belongs to the worker until
/// the worker clears `busy`.
struct IdentRecord {
  static constexpr std::size_t kPerSegment = 512;  // 10 s at 50 Hz: the default segment is 5.4 s
  core::IdentPlan plan;
  std::vector<IdentSample> samples;  // kMaxIdentSegments * kPerSegment, allocated once
  std::array<std::size_t, core::kMaxIdentSegments> count{};
  // A segment during which its drone left the law (a supervisor rule: keep-clear, mocap lost,
  // landing): its record has a gap and is not fitted.
  std::array<bool, core::kMaxIdentSegments> disturbed{};
  std::atomic<bool> busy{false};  // true from hand-off until the worker is done with it
  IdentRecord() : samples(core::kMaxIdentSegments * kPerSegment) {}
  IdentSample* segment(std::size_t s) noexcept { return samples.data() + s * kPerSegment; }
  const IdentSample* segment(std::size_t s) const noexcept {
    return samples.data() + s * kPerSegment;
  }
};

/// Where a finished record goes (IdentWorker; tests may record the hand-off).
class IdentSink {
 public:
  virtual ~IdentSink() = default;
  /// Takes the finished record (busy is already set). Control-loop safe.
  virtual void submit(IdentRecord& record) noexcept = 0;
};

class IdentFlight {
 public:
  enum class State : std::uint8_t { idle, flying };

  /// Not control-loop safe (allocates the record).
  IdentFlight() = default;

  /// Starts a flight of `plan` at time t; false (with a reason) when one runs, the last record
  /// is still being fitted, or the plan is empty. Control-loop safe.
  bool begin(const core::IdentPlan& plan, double t, const char** why) noexcept;
  /// Aborts the flight (nothing is fitted). Control-loop safe.
  void abort() noexcept { state_ = State::idle; }
  bool flying() const noexcept { return state_ == State::flying; }
  bool fitting() const noexcept { return record_.busy.load(std::memory_order_acquire); }

  /// Advances the schedule to time t; returns true when the flight just ended (and was handed to
  /// `sink`). Call once per tick before the drones' control. Control-loop safe.
  bool advance(double t, IdentSink* sink) noexcept;
  /// Whether drone i is under test this tick. Control-loop safe.
  bool testing(std::size_t i) const noexcept;
  /// The segment's hold target for the drone under test (its start pose, captured from `st` on
  /// the segment's first tick). On that tick the step's first sign is chosen so that the drone
  /// moves away from `nearest` (the closest other drone, null: none) along a horizontal axis: it
  /// goes out and comes back, so its excursion never points at its neighbour. Control-loop safe.
  core::Target target(const core::DroneStatus& st, const core::Vec3* nearest) noexcept;
  /// Marks the running segment disturbed (its drone left the law); true the first time.
  /// Control-loop safe.
  bool disturb() noexcept;
  /// Applies the open-loop stick to `rc` and clears the axis's PID state. Control-loop safe.
  void override(tello::RcCommand& rc, core::LawState& law) const noexcept;
  /// Records the tick (command in `rc`, measurement from `st`). Control-loop safe.
  void record(const core::DroneStatus& st, double t, const tello::RcCommand& rc) noexcept;

  /// The running flight's progress: the segment index and count. Control-loop safe.
  std::size_t segment() const noexcept { return now_.segment; }
  const core::IdentPlan& plan() const noexcept { return record_.plan; }

 private:
  IdentRecord record_;
  State state_ = State::idle;
  double t0_ = 0.0;
  core::IdentNow now_;
  std::size_t started_segment_ = SIZE_MAX;  // the segment whose start pose is captured
  core::Vec3 start_pos_ = core::Vec3::Zero();
  double start_yaw_ = 0.0;
  double sign_ = 1.0;  // the step's first direction this segment (+1 or -1)
  double last_yaw_ = 0.0, unwrapped_yaw_ = 0.0;
};

}  // namespace skein::daemon
