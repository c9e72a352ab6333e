// skeind's pure per-tick step: ControlStep turns a Snapshot (poses, telemetry, operator
// requests) into Outputs (rc per drone, wanted actions, replies, log records, status views).
// It orchestrates the rooms of the flight path:
//   core::Supervisor          what each drone does (core/supervisor.hpp)
//   operator_commands         requests -> commands, refusals, reload checks
//   FormationSwitch           form-up and formation switches (planned off the loop by a Planner)
//   core::setpoint            each drone's set-point by mode (core/setpoint.hpp)
//   the law                   the formation law (eq. 1-9, core/formation_law.hpp) and the PIDs
//                             (eq. 10-12)
//   tick_record               each drone's DroneRecord, the log records and event texts
// step() is deterministic (time injected, no threads, no clocks) and never allocates, locks,
// logs or blocks: every buffer is sized at construction. Reloads arrive as a Config built and
// normalised (resolve_generated_formations) outside the loop; the loop only copies numbers out
// of it and swaps the pointer.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "skein/config/config.hpp"
#include "skein/core/external_reference.hpp"
#include "skein/core/formation_law.hpp"
#include "skein/core/limits.hpp"
#include "skein/core/predictor.hpp"
#include "skein/core/reference_path.hpp"
#include "skein/core/remote_leader.hpp"
#include "skein/core/supervisor.hpp"
#include "skein/daemon/formation_switch.hpp"
#include "skein/daemon/ident_flight.hpp"
#include "skein/daemon/planner.hpp"
#include "skein/daemon/protocol.hpp"
#include "skein/daemon/tick_record.hpp"
#include "skein/mocap/pose_buffer.hpp"
#include "skein/tello/fleet_io.hpp"

namespace skein::daemon {

using core::kMaxDrones;      // fixed capacity of plan records (core/limits.hpp)
using core::kMaxFormations;  // fixed capacity of the slot table (core/limits.hpp)
inline constexpr std::size_t kMaxOpsPerTick = 8;  // operator requests taken per tick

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
  core::TelloState tello;  // tof, h, vgx/vgy/vgz, yaw of the last state datagram
  // Identity (issue 13): the current address, the serial the drone reported, the verdict.
  char address[16] = {};
  char serial[tello::kMaxSerial + 1] = {};
  tello::Identity identity = tello::Identity::unchecked;
};

struct Snapshot {
  std::int64_t now_ns = 0;  // CLOCK_MONOTONIC, for the log records
  std::span<const DroneSnapshot> drones;
  std::span<const OpRequest> requests;
  /// The external leader reference's latest sample (the DDS bridge's; null: none). Flown when
  /// the trajectory is "external" (kExternalTrajectory).
  const core::ReferenceSample* reference = nullptr;
  /// The external leader reference's latest Path (nav_msgs/Path, the DDS bridge's; null: none):
  /// sampled at now_ns when it is newer than `reference` (core/reference_path.hpp).
  const core::ReferencePath* path = nullptr;
  /// The remote leader's latest share (dds.remote_leader; null: none). With a remote leader the
  /// supervisor holds one more drone than the config (the leader, index size()), never
  /// commanded: its input is this sample (core/remote_leader.hpp).
  const core::RemoteLeaderSample* remote_leader = nullptr;
  /// The leader's daemon with dds.follower_daemons: each follower daemon's latest state, in the
  /// listed order (core/cross_switch.hpp; empty: none received, the daemons are silent).
  std::span<const core::FollowerSample> followers;
};

class ControlStep {
 public:
  /// Takes ownership of the config (generated formations are resolved here). Throws
  /// std::invalid_argument for a config the loop cannot run (too many drones or formations,
  /// unknown leader). Not control-loop safe.
  /// `ident`: where a finished identification flight's record goes (null: nowhere, the flight
  /// still flies).
  ControlStep(std::unique_ptr<config::Config> cfg, Planner& planner, IdentSink* ident = nullptr);
  ~ControlStep();
  ControlStep(const ControlStep&) = delete;
  ControlStep& operator=(const ControlStep&) = delete;

  /// Buffers for step(). Not control-loop safe.
  Outputs make_outputs() const;

  /// One tick at time t (seconds, the clock of the pose capture times: CLOCK_MONOTONIC ns * 1e-9):
  /// control() then record(). Control-loop safe.
  void step(const Snapshot& s, double t, Outputs& out) noexcept;
  /// The part of a tick the rc need (issue #18): inputs, the supervisor, requests and their
  /// replies, the switch phase, each drone's law -> out.rc, out.actions, out.replies (and the
  /// events those write). The loop sends the rc right after it, then calls record().
  /// Control-loop safe.
  void control(const Snapshot& s, double t, Outputs& out) noexcept;
  /// control() in parts, so the loop can hand the first drones' rc to the I/O thread while it
  /// computes the rest (issue #18, pipelining): control_fleet() is everything before the
  /// per-drone law (inputs, supervisor, requests, switch phase), then control_drones(b, e) runs
  /// drone i's law for b <= i < e (clamped to size()). control_fleet() then control_drones()
  /// over consecutive ranges covering [0, size()) in order makes exactly what control() makes:
  /// control() = control_fleet(s, t, out); control_drones(0, size(), out). Control-loop safe.
  void control_fleet(const Snapshot& s, double t, Outputs& out) noexcept;
  void control_drones(std::size_t begin, std::size_t end, Outputs& out) noexcept;
  /// The rest of the same tick, for the log and the status only: each drone's DroneRecord
  /// (out.views, a tick LogRecord), the once-a-second "link" events (200 snprintf at 200
  /// drones), the supervisor's events, the fleet view. `s` is the Snapshot control() got. The
  /// rc do not wait for it. Call once after each control(). Control-loop safe.
  void record(const Snapshot& s, Outputs& out) noexcept;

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
  /// The form-up / switch phase.
  FormationSwitch::Phase switch_phase() const noexcept { return fs_.phase(); }

 private:
  void take_inputs(const Snapshot& s, Outputs& out) noexcept;
  void take_views(const Snapshot& s, Outputs& out) const noexcept;
  void handle(const OpRequest& r, double t, Outputs& out) noexcept;
  void request_switch(const OpRequest& r, int f, double t, Outputs& out) noexcept;
  void handle_reload(const OpRequest& r, Outputs& out) noexcept;
  void handle_identify(const OpRequest& r, double t, Outputs& out) noexcept;
  void advance_identify(double t, Outputs& out) noexcept;
  void poll_plan(double t, Outputs& out) noexcept;
  void control_drone(std::size_t i, double t, double dt, Outputs& out) noexcept;
  void log_events(const Snapshot& s, double t, Outputs& out) noexcept;
  void fill_fleet(Outputs& out) const noexcept;
  void reply(Outputs& out, std::uint64_t id, bool ok, const char* text,
             const config::Config* release = nullptr) noexcept;
  void event(Outputs& out, int drone, const char* kind, const char* text) noexcept;
  void load_table(const config::Config& c) noexcept;
  void command_slots() noexcept;              // every drone to the active formation's slot
  void begin_flight(int formation) noexcept;  // a start: slots, law and phase reset
  PlanLimits plan_limits() const noexcept;

  std::unique_ptr<const config::Config> cfg_;
  Planner& planner_;
  std::size_t n_;
  std::size_t leader_;
  core::Supervisor sup_;
  void load_gains(const config::Config& c) noexcept;  // gains_ per drone (manual or auto)
  core::KinematicState state_at(std::size_t j, double t, double t_to) const noexcept;
  double horizon(std::size_t i) const noexcept;
  void remember(std::size_t i, double t, const tello::RcCommand& rc) noexcept;
  core::Vec3 leader_acceleration(double ahead_s) const noexcept;
  const core::Vec3* nearest_other(std::size_t i) const noexcept;

  IdentSink* ident_sink_;
  IdentFlight ident_;
  std::vector<core::LawGains> gains_;          // per drone (its model; auto-tuned or manual)
  std::vector<core::CommandHistory> history_;  // per drone: rc sent, for the predictor
  std::vector<core::Slot> table_;              // kMaxFormations * n_: formation f's slot of drone i
  std::vector<core::Slot> cur_slot_;           // per drone
  std::vector<core::LawState> law_;            // per drone
  std::vector<core::DroneMode> prev_mode_;
  std::vector<core::DroneInput> inputs_;
  std::vector<LawTick> law_out_;  // per drone: this tick's law output, for record()
  FormationSwitch fs_;
  int formation_ = 0;
  int trajectory_ = 0;
  std::int64_t now_ns_ = 0;
  double last_t_ = 0;
  double dt_ = 0;                // control_fleet()'s dt, for control_drones()
  double last_link_log_ = -1e9;  // the last "link" quality events (once a second)
  bool stepped_ = false;
  core::FleetState prev_state_ = core::FleetState::idle;
  char alert_[104] = {};  // the latest identity/telemetry check failure (status "alert")
  std::uint32_t tick_ = 0;
  // The external leader reference (trajectory "external", core/external_reference.hpp).
  void reference_rules(const Snapshot& s, double t) noexcept;
  core::ReferenceSample ref_;
  double ref_since_ = 0.0;  // its age counts from here at the latest (selected, flying began)
  core::Vec3 ref_target_ = core::Vec3::Zero();  // the leader's target last tick
  double ref_yaw_ = 0.0;
  // The remote leader (dds.remote_leader, core/remote_leader.hpp): leader_ == n_.
  void remote_rules(const Snapshot& s) noexcept;
  void follow_remote(double t, Outputs& out) noexcept;
  double last_follow_refusal_ = -1e18;
  bool no_rejoin_ = false;  // core::rejoin_latch: landed for a lost leader, no start on its own
  const char* drone_name(int i) const noexcept;
  bool remote_ = false;
  core::RemoteLeaderSample remote_sample_;
  // Formation switches across daemons (core/cross_switch.hpp). The leader's daemon (cross_:
  // dds.follower_daemons listed) plans one switch over every daemon's followers, shares it and
  // waits for the acks; a follower daemon (remote_) holds the shared switch, acks it, flies it
  // on go.
  void advance_acks(double t, Outputs& out) noexcept;
  bool check_formup(double t, Outputs& out) noexcept;
  // The form-up across daemons (core/cross_switch.hpp). The leader's daemon: xf_ its step.
  enum class CrossFormup : std::uint8_t {
    none,        // no form-up across daemons (the mark is shared while taking off)
    ready_wait,  // its followers hold; waiting for every follower daemon's formup_wait
    planning,    // the joint plan is being made
    acking,      // shared: waiting for the acks
    fallback,    // no joint form-up: its own plan, checked against the others' drones
    flying,      // the paths are flown (joint from the go, or its own)
    held         // its followers hold where they are (alert): until the fleet is down
  };
  void begin_cross_formup(double t, Outputs& out) noexcept;
  void advance_cross_formup(double t, Outputs& out) noexcept;
  void advance_formup_acks(double t, Outputs& out) noexcept;
  void formup_planned(double t, Outputs& out) noexcept;
  void formup_fallback(double t, Outputs& out, const char* why) noexcept;
  void formup_held(Outputs& out, const char* why) noexcept;
  std::span<const core::FollowerSample> listed_followers() const noexcept;
  CrossFormup xf_ = CrossFormup::none;
  double xf_since_ = 0;
  // The leader's daemon's leader waits where it took off (lead_at_, lead_yaw_) while a form-up
  // across daemons is pending (lead_hold_): advance_leader_hold, leader_waits.
  void advance_leader_hold(double t, Outputs& out) noexcept;
  bool leader_waits() const noexcept;
  bool lead_hold_ = false;
  core::Vec3 lead_at_ = core::Vec3::Zero();
  double lead_yaw_ = 0;
  bool joint_flown_ = false;  // the wait ended with the joint form-up flown (its go given)
  bool way_held_ = false;     // the leader holds: its way is not clear (core/leader_way.hpp)
  char way_saved_[sizeof alert_] = {};  // the alert before that hold
  // The leader's way after a wait that ended without the joint form-up: clear of the follower
  // daemons' drones (core::check_leader_way), else the alert; leader_start its end.
  bool leader_way_clear(double t, Outputs& out) noexcept;
  bool leader_start(core::Vec3& at) const noexcept;
  // A follower daemon: the mark was seen since its start (the leader's daemon plans the
  // form-up), it waits for the plan (none held or dropped yet), since when, alerted.
  void follow_formup(double t, Outputs& out) noexcept;
  // A follower daemon's own form-up (no mark seen: a late join) against the leader daemon's
  // followers (its share) and its leader: core::check_join. False: held (alert).
  bool join_clear(Outputs& out) noexcept;
  void drop_formup(Outputs& out, const char* why) noexcept;
  bool formup_mark_ = false;
  bool formup_wait_ = false;
  double formup_since_ = 0;
  bool formup_alerted_ = false;
  void withdraw_switch(Outputs& out, std::uint64_t op, const char* why) noexcept;
  void follow_switch(double t, Outputs& out) noexcept;
  void fill_follower_state(Outputs& out) const noexcept;
  bool remote_fresh(double t) const noexcept;
  bool follower_active(std::size_t i) const noexcept;
  bool cross_ = false;
  std::array<core::FollowerSample, core::kMaxFollowerDaemons> followers_{};
  std::size_t n_followers_ = 0;  // follower daemons' states received (listed order)
  core::AckBook acks_;
  std::uint64_t ack_op_ = 0;
  std::uint32_t switch_id_ = 0;
  core::SharedSwitch shared_;
  std::uint32_t held_id_ = 0;    // a follower daemon: the switch it holds (acked) or flies
  std::uint32_t done_id_ = 0;    // ... the last one it refused, dropped or flew (not held again)
  std::uint32_t waited_id_ = 0;  // ... the last one it said it cannot hold yet (its form-up)
  std::uint32_t share_seq_ = 0;  // ... the last share's seq (backwards: A restarted, ids repeat)
  std::vector<std::string> own_names_;  // this daemon's drones
  std::unique_ptr<bool[]> active_;      // per drone: airborne, tracked, not retired
};

}  // namespace skein::daemon
