// skeind's flight path: the pure per-tick step (ControlStep) and the fixed-rate thread shell
// around it (ControlLoop), plus the formation-switch planner that runs OUTSIDE the loop.
//
// ControlStep::step() is deterministic (time injected, no threads, no clocks): it turns a
// Snapshot (poses, telemetry, operator requests) into Outputs (rc per drone, wanted actions,
// replies, log records, status views) through core::Supervisor (what each drone does), the
// formation law (eq. 1-9, core/formation_law.hpp) and the PIDs (eq. 10-12). It never allocates,
// locks, logs or blocks: every buffer is sized at construction.
//
// A formation switch needs the Hungarian assignment and a planned transition, which allocate.
// The step therefore hands a fixed-size PlanRequest to a Planner (ThreadPlanner: a worker thread
// behind two SPSC rings; InlinePlanner: synchronous, for tests) and starts the switch when the
// PlanResult comes back a few ms later; the operator's reply is sent then. Reloads arrive as a
// Config built and normalised (resolve_generated_formations) outside the loop; the loop only
// copies numbers out of it and swaps the pointer.
//
// ControlLoop runs step() on its own thread at loop.rate_hz on ABSOLUTE deadlines
// (clock_nanosleep TIMER_ABSTIME, CLOCK_MONOTONIC), timer slack 1 us, optional SCHED_FIFO +
// mlockall (warnings logged before the first tick), and records lateness, compute time and
// overruns (p99 from fixed histograms).
// With loop.align_to_mocap, a tick starts as soon as a mocap frame arrives (LoopIo::frames,
// notified by the mocap receiver thread) inside a window of +-half a frame period (at most half a
// loop period) around its nominal deadline; no frame in the window -> it starts at the window's
// end, so a stalled stream never stops the loop. The nominal deadlines stay absolute, so the mean
// rate stays loop.rate_hz. An aligned tick's lateness is measured from the frame's receive time.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "skein/config/config.hpp"
#include "skein/core/formation_law.hpp"
#include "skein/core/limits.hpp"
#include "skein/core/supervisor.hpp"
#include "skein/core/transition.hpp"
#include "skein/daemon/fleet_status.hpp"
#include "skein/daemon/protocol.hpp"
#include "skein/mocap/pose_buffer.hpp"
#include "skein/rt/frame_signal.hpp"
#include "skein/rt/spsc_ring.hpp"
#include "skein/tello/fleet_io.hpp"

namespace skein::daemon {

class FlightLogger;

using core::kMaxDrones;      // fixed capacity of plan records (core/limits.hpp)
using core::kMaxFormations;  // fixed capacity of the slot table (core/limits.hpp)
inline constexpr std::size_t kMaxOpsPerTick = 8;  // operator requests taken per tick

// ---- formation-switch planning (outside the loop) -------------------------------------------

/// Everything the planner needs, copied out of the loop (trivially copyable).
struct PlanRequest {
  std::uint64_t op_id = 0;
  int formation = -1;                  // target formation index
  std::size_t n = 0;                   // active followers
  int drone[kMaxDrones] = {};          // their drone indices
  core::Slot start[kMaxDrones] = {};   // their current (commanded) slots
  double current[kMaxDrones][3] = {};  // their measured leader-frame positions (lx, ly, dz)
  std::size_t m = 0;                   // target slots
  core::Slot target[kMaxDrones] = {};
  double duration_s = 3.0;   // the shortest switch
  double max_speed_mps = 0;  // > 0: lengthen it so no path peaks above this (leader frame)
  double min_separation_m = 0.5;
  bool assign = true;  // false: follower k goes to target[k] (the config's initial mapping)
};

/// The planned switch (trivially copyable).
struct PlanResult {
  std::uint64_t op_id = 0;
  int formation = -1;
  bool feasible = false;
  char reason[160] = {};
  std::size_t n = 0;
  int drone[kMaxDrones] = {};
  core::SlotPath path[kMaxDrones] = {};
  double total_duration_s = 0;
  double min_separation_m = 0;
};

/// Hungarian assignment (core/assignment.hpp) of the active followers to the target slots on
/// squared leader-frame distances, then a planned transition (core/transition.hpp).
/// NOT control-loop safe (allocates).
PlanResult plan_switch(const PlanRequest& req) noexcept;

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

/// Replaces every generated formation (`generate:`) by a listed one: the followers in config
/// order take make_v/make_column/... slots. Call on every config before it reaches the loop.
/// Not control-loop safe. Throws std::invalid_argument if the formation is not listable.
void resolve_generated_formations(config::Config& cfg);

/// The supervisor thresholds from a config's safety and control sections.
core::SupervisorParams supervisor_params(const config::Config& cfg);
/// The law gains from a config's control section.
core::LawGains law_gains(const config::ControlConfig& c);

// ---- the pure step ----------------------------------------------------------------------

/// One drone's inputs for a tick (poses already Z-up, telemetry already mapped to core enums).
struct DroneSnapshot {
  mocap::BodySample pose;
  core::BindingState binding;  // mocap::PoseBuffer::read_binding (start refused unless bound)
  core::LinkState link = core::LinkState::connecting;
  core::FlightStatus flight = core::FlightStatus::landed;
  int battery = -1;  // percent; -1 unknown (the battery rule is then not applied)
  // Link quality and the last action: carried to the status and (once a second) the flight log.
  tello::LinkQuality quality;
  tello::ActionStatus action;
};

struct Snapshot {
  std::int64_t now_ns = 0;  // CLOCK_MONOTONIC, for the log records
  std::span<const DroneSnapshot> drones;
  std::span<const OpRequest> requests;
};

/// The latest action the supervisor wants for a drone; the shell sends it when `seq` changes.
struct ActionOut {
  core::Action action = core::Action::none;
  std::uint32_t seq = 0;
};

/// Everything one tick produces. Sized at construction (make_outputs()); step() only fills.
struct Outputs {
  std::vector<tello::RcCommand> rc;
  std::vector<ActionOut> actions;
  std::vector<DroneView> views;
  FleetView fleet;
  std::vector<OpReply> replies;  // capacity; n_replies used
  std::size_t n_replies = 0;
  std::vector<LogRecord> logs;  // capacity; n_logs used
  std::size_t n_logs = 0;
  std::uint64_t dropped_logs = 0;  // records that did not fit this tick
};

class ControlStep {
 public:
  /// Takes ownership of the config (generated formations are resolved here). Throws
  /// std::invalid_argument for a config the loop cannot run (too many drones or formations,
  /// unknown leader). Not control-loop safe.
  ControlStep(std::unique_ptr<config::Config> cfg, Planner& planner);
  ~ControlStep();
  ControlStep(const ControlStep&) = delete;
  ControlStep& operator=(const ControlStep&) = delete;

  /// Buffers for step(). Not control-loop safe.
  Outputs make_outputs() const;

  /// One tick at time t (seconds, the clock of the pose capture times: CLOCK_MONOTONIC ns * 1e-9).
  /// Control-loop safe.
  void step(const Snapshot& s, double t, Outputs& out) noexcept;

  std::size_t size() const noexcept { return n_; }
  const core::Supervisor& supervisor() const noexcept { return sup_; }
  /// The running config (replaced by reloads). Read it only from the loop's thread or while the
  /// loop is not running.
  const config::Config& config() const noexcept { return *cfg_; }
  /// Index of the active formation / trajectory in config().
  int formation() const noexcept { return formation_; }
  int trajectory() const noexcept { return trajectory_; }
  /// The slot drone i is commanded to now (followers), leader frame.
  const core::Slot& slot(std::size_t i) const noexcept { return cur_slot_[i]; }

 private:
  void handle(const OpRequest& r, double t, Outputs& out) noexcept;
  void handle_reload(const OpRequest& r, Outputs& out) noexcept;
  void poll_plan(double t, Outputs& out) noexcept;
  void reply(Outputs& out, std::uint64_t id, bool ok, const char* text,
             const config::Config* release = nullptr) noexcept;
  LogRecord* log(Outputs& out) noexcept;
  void event(Outputs& out, std::int64_t now_ns, int drone, const char* kind,
             const char* text) noexcept;
  void binding_event(Outputs& out, std::size_t i, const core::BindingState& b) noexcept;
  bool load_tables(const config::Config& c, bool commit, char* why, std::size_t n) noexcept;
  int find_formation(const config::Config& c, const char* name) const noexcept;
  int find_trajectory(const config::Config& c, const char* name) const noexcept;
  void control(std::size_t i, double t, double dt, Outputs& out) noexcept;
  int drone_by_name(const char* name) const noexcept;
  void begin_switch(double t, Outputs& out) noexcept;
  void submit_formup() noexcept;
  void index_plan() noexcept;

  std::unique_ptr<const config::Config> cfg_;
  Planner& planner_;
  std::size_t n_;
  std::size_t leader_;
  core::Supervisor sup_;
  core::LawGains gains_;
  std::vector<core::Slot> table_;     // kMaxFormations * n_: formation f's slot of drone i
  std::vector<core::Slot> cur_slot_;  // per drone
  std::vector<core::LawState> law_;   // per drone
  std::vector<core::DroneMode> prev_mode_;
  std::vector<core::DroneInput> inputs_;
  std::vector<int> plan_index_;  // per drone: its path in plan_, or -1
  int formation_ = 0;
  int trajectory_ = 0;
  std::int64_t now_ns_ = 0;
  double last_t_ = 0;
  double last_link_log_ = -1e9;  // the last "link" quality events (once a second)
  bool stepped_ = false;
  // the switch being planned / flown
  std::uint64_t pending_op_ = 0;
  bool plan_pending_ = false;
  bool switch_active_ = false;
  // form-up: from taking_off to forming, the followers fly planned paths (leader frame) from
  // where they took off to their slots, so they never cross the leader or each other
  bool formup_pending_ = false;
  bool formup_active_ = false;
  core::FleetState prev_state_ = core::FleetState::idle;
  std::vector<core::Slot> start_slot_;  // per drone: where it was (leader frame) at form-up
  double switch_start_ = 0;
  std::unique_ptr<PlanRequest> plan_req_;
  std::unique_ptr<PlanResult> plan_;
  std::unique_ptr<PlanResult> plan_in_;
  std::uint32_t tick_ = 0;
};

// ---- the thread shell ---------------------------------------------------------------------

/// Everything the loop talks to (owned by the daemon; must outlive the loop).
struct LoopIo {
  mocap::PoseBuffer* poses = nullptr;  // slot i = drone i
  tello::FleetIo* fleet = nullptr;
  rt::SpscRing<OpRequest>* requests = nullptr;  // from the control socket
  rt::SpscRing<OpReply>* replies = nullptr;     // to the control socket
  FlightLogger* log = nullptr;                  // may be null
  FleetStatus* status = nullptr;
  /// Notified by the mocap Source after each frame (its on_frame callback); required when
  /// loop.align_to_mocap is on. Owned by the caller; must outlive the Source's thread.
  const rt::FrameSignal* frames = nullptr;
};

/// Fixed-bin histogram of durations (1 us bins up to 20 ms, one overflow bin). Control-loop safe
/// add(); percentile() is O(bins).
class Histogram {
 public:
  static constexpr std::size_t kBins = 20001;
  Histogram() : bins_(kBins, 0) {}  // allocates: construct outside the loop
  void add(std::int64_t ns) noexcept;
  /// The smallest bin upper edge (us) below which fraction p of the samples lie.
  double percentile_us(double p) const noexcept;
  std::uint64_t count() const noexcept { return count_; }
  double max_us() const noexcept { return static_cast<double>(max_ns_) / 1000.0; }

 private:
  std::vector<std::uint32_t> bins_;
  std::uint64_t count_ = 0;
  std::int64_t max_ns_ = 0;
};

class ControlLoop {
 public:
  /// `mocap_rate_hz` sizes the align_to_mocap window (ignored when that is off). Throws
  /// std::invalid_argument for a rate out of (0, 1000], or alignment without io.frames or with
  /// mocap_rate_hz < rate_hz.
  ControlLoop(ControlStep& step, LoopIo io, const config::LoopConfig& cfg,
              double mocap_rate_hz = 0.0);
  ~ControlLoop();  // stop()
  ControlLoop(const ControlLoop&) = delete;
  ControlLoop& operator=(const ControlLoop&) = delete;

  /// Real-time setup (mlockall, SCHED_FIFO if configured, warnings logged), then starts the
  /// thread. Never call from the loop.
  void start();
  /// Stops and joins. Idempotent.
  void stop();

  /// Requests from the daemon's own thread (signals: land all on SIGTERM, reload on SIGHUP):
  /// a second SPSC pair so that the control socket stays the only producer of its ring.
  /// Single producer: the daemon's main thread.
  bool push_local(const OpRequest& r) noexcept { return local_in_.push(r); }
  bool pop_local_reply(OpReply& r) noexcept { return local_out_.pop(r); }
  /// Ids of local requests carry this bit, so replies are routed back here.
  static constexpr std::uint64_t kLocalBit = 1ULL << 63;

  /// Ticks started by a mocap frame (align_to_mocap), and ticks that reached the window's end
  /// without one. Any thread.
  std::uint64_t aligned_ticks() const noexcept {
    return aligned_ticks_.load(std::memory_order_relaxed);
  }
  std::uint64_t unaligned_ticks() const noexcept {
    return unaligned_ticks_.load(std::memory_order_relaxed);
  }

  /// Ticks completed (the watchdog's heartbeat). Any thread.
  std::uint64_t heartbeat() const noexcept { return heartbeat_.load(std::memory_order_acquire); }
  /// Debug only (skeind --debug-allow-stall, SIGUSR1): the loop sleeps `ms` at its next tick,
  /// so the heartbeat stops. Any thread.
  void request_stall(int ms) noexcept { stall_ms_.store(ms, std::memory_order_release); }

 private:
  void run() noexcept;
  /// Sleeps until the tick due at `next` may start; returns the wake time and sets `late` (ns).
  /// Control-loop safe (it is the loop's only blocking call).
  std::int64_t wait_for_tick(std::int64_t next, std::int64_t& late) noexcept;

  ControlStep& step_;
  LoopIo io_;
  config::LoopConfig cfg_;
  std::int64_t align_half_ns_ = 0;  // half the align window; 0 = not aligned
  std::atomic<std::uint64_t> aligned_ticks_{0}, unaligned_ticks_{0};
  Outputs out_;
  std::vector<DroneSnapshot> snap_;
  std::vector<OpRequest> ops_;
  std::vector<std::uint32_t> sent_seq_;
  std::vector<OpReply> backlog_;  // replies the ring refused, retried next tick
  std::size_t n_backlog_ = 0;
  rt::SpscRing<OpRequest> local_in_{8};
  rt::SpscRing<OpReply> local_out_{8};
  Histogram lateness_, compute_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> go_{false};
  std::atomic<std::uint64_t> heartbeat_{0};
  std::atomic<int> stall_ms_{0};
  std::uint64_t overruns_ = 0, late_ = 0, dropped_replies_ = 0, dropped_logs_ = 0;
  std::thread thread_;
};

}  // namespace skein::daemon
