// The flight supervisor: what every drone should be doing right now, and the safety rules.
//
// Pure and deterministic: the caller injects time `t` (seconds on one monotonic clock, the same
// clock the pose sample times use) and every input; nothing here reads a clock, a socket or logs.
// The constructor allocates (sized to the drone count); every other member is control-loop safe
// (no allocation, no lock, no log, no block).
//
// Fleet states: idle -> (start) taking_off -> forming -> flying <-> switching
//               any airborne state -> holding (operator or leader lost) -> back / landing
//               landing -> landed -> idle;  any -> emergency (latched until stop).
// Per drone a MODE is decided each tick from the fleet state and the per-drone rules, in this
// order of precedence (first match wins):
//   1. not airborne (telemetry says landed)          -> off (or takeoff while taking off)
//   2. link lost                                     -> off: uncontrolled; retired; its last
//                                                       position becomes an obstacle (rule 7)
//   3. retired (battery, geofence, mocap land timeout, operator `land DRONE`, link came back)
//                                                    -> land (the formation continues without it;
//                                                       a retired LEADER lands the whole fleet)
//   4. mocap lost > mocap_hover_timeout_s            -> hover (rc 0 0 0 0)
//      (> mocap_land_timeout_s retires a follower; the leader's loss is rule 5)
//   5. fleet holding (operator hold, or leader mocap lost > leader_hold_timeout_s; the leader
//      lost > leader_land_timeout_s lands every drone) -> hold (its position when the hold began)
//   6. a drone found airborne while the fleet is idle/landed (e.g. at daemon start)
//                                                    -> hold for stray_hold_s, then land
//   7. closer than min_separation_m to a higher-priority drone (the leader first, then lower
//      index) or to an uncontrolled drone's last position -> keep_clear: it stops its approach
//      and backs off along the line between them (DroneStatus::avoid_point is the other drone;
//      the daemon steers to 2 x min_separation_m from it, holding altitude and yaw)
//   8. the fleet state's mode: takeoff / track (leader) / form (followers) / land / emergency.
//   A telemetry mismatch (below) makes a drone hover (rc 0 0 0 0) from rule 4 on, latched until
//   the operator lands it or stops the flight.
// Staggered takeoff (params.checks.staggered_takeoff, on by default): in taking_off the drones
// take off one at a time, the leader first, then config order. Drone k's takeoff is requested
// once drone k-1's BODY has risen takeoff_rise_m above where it sat at start (not when its
// takeoff `ok` comes: a real Tello answers after 5-7 s, its body rises within ~2 s). The identity
// check: a not-yet-launched drone's body that rises while the launched one's has not names the
// pair (swapped addresses, swapped rigid bodies, a wrong serial); no body risen within
// identity_timeout_s while the launched drone's telemetry says it is up (flying, or its tof rose)
// is a failure too. Either lands that drone (Reason::identity) and refuses the flight: every
// airborne drone lands (landing -> landed). note(i) says what was found.
// In flight (forming, flying, switching, holding), each airborne drone's mocap is compared with
// its own telemetry (core/flight_checks.hpp): height against tof, body-frame velocity against
// vgx/vgy, yaw rate against the Tello's; a disagreement held for telemetry_window_s latches
// Reason::telemetry_mismatch (hover) and note(i) says which quantity and by how much.
// Pose plausibility: a new sample farther than max_speed_mps * dt + jump_tolerance_m from the last
// accepted one, or a tilt above max_tilt_rad, or is not tracking-valid, is rejected (counted) and
// treated as a dropout. After reseed_count consecutive rejected samples that agree with each other
// (each plausible from the previous one), the track is re-seeded from them (a real relocation).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "skein/core/action.hpp"
#include "skein/core/body_binding.hpp"
#include "skein/core/drone_link.hpp"
#include "skein/core/flight_checks.hpp"
#include "skein/core/geometry.hpp"
#include "skein/core/neighbour_grid.hpp"

namespace skein::core {

enum class FleetState : std::uint8_t {
  idle,
  taking_off,
  forming,
  flying,
  switching,
  holding,
  landing,
  landed,
  emergency
};
enum class DroneMode : std::uint8_t {
  off,
  takeoff,
  track,
  form,
  hover,
  hold,
  keep_clear,
  land,
  emergency
};
/// Why a drone is in its mode (the rule that decided it).
enum class Reason : std::uint8_t {
  none,
  fleet,          // the fleet state's mode (rule 8)
  operator_land,  // `land DRONE`
  battery,
  geofence,
  mocap_lost,
  link_lost,
  link_back,  // the link came back after a loss: land it
  leader_lost,
  separation,
  stray,  // airborne while the fleet is idle (found flying at start)
  takeoff_failed,
  identity,            // staggered takeoff: the body that rose is not this drone's (note(i))
  telemetry_mismatch,  // in flight: mocap disagrees with the drone's own telemetry (note(i))
};
// Action (none, takeoff, land, emergency, stop; the supervisor never emits stop): core/action.hpp.

const char* to_string(FleetState s) noexcept;
const char* to_string(DroneMode m) noexcept;
const char* to_string(Reason r) noexcept;
const char* to_string(Action a) noexcept;

/// Every rule's threshold (the daemon fills it from config::SafetyConfig + ControlConfig).
struct SupervisorParams {
  double mocap_hover_timeout_s = 0.3;
  double mocap_land_timeout_s = 1.5;
  double leader_hold_timeout_s = 0.3;
  double leader_land_timeout_s = 2.0;
  Vec3 geofence_min = Vec3(-3, -3, 0);
  Vec3 geofence_max = Vec3(3, 3, 2.5);
  double geofence_lookahead_s = 0.5;
  double min_separation_m = 0.5;
  double battery_floor_pct = 15.0;
  double max_speed_mps = 3.0;
  double jump_tolerance_m = 0.03;  // plus this much (noise, frame-time jitter between samples)
  double max_tilt_rad = 1.4;
  double form_up_s = 4.0;           // forming -> flying after this long (leader waits at its start)
  double takeoff_timeout_s = 25.0;  // not every drone airborne by then: land all
  double land_retry_s = 5.0;        // re-request land while a landing drone still flies
  double stray_hold_s = 2.0;        // a drone found flying at start is held this long, then landed
  double landed_dwell_s = 1.0;      // landed -> idle after this long
  int reseed_count = 5;             // consecutive agreeing rejected samples that re-seed a track
  double velocity_alpha = 0.3;      // low-pass weight of a new finite-difference velocity
  // The external leader reference (core/external_reference.hpp): older than this is a lost
  // leader (rule 5), with the same hold-then-land grace as a mocap loss.
  double reference_timeout_s = 0.5;
  FlightCheckParams checks;  // staggered takeoff, identity and telemetry checks
};

/// One drone's inputs for one tick.
struct DroneInput {
  LinkState link = LinkState::connecting;
  FlightStatus flight = FlightStatus::landed;
  double battery_pct = 100.0;
  bool has_sample = false;     // a mocap sample exists (ever)
  double sample_time_s = 0.0;  // capture time of the latest sample (same clock as t)
  bool sample_valid = false;   // tracking-valid flag of the latest sample
  Vec3 position = Vec3::Zero();
  Quat orientation = Quat::Identity();
  /// The mocap body binding (mocap::PoseBuffer::read_binding); `start` is refused unless bound.
  /// A binding that breaks in flight stops the poses, so the mocap-loss rules act.
  BindingState binding;
  /// The Tello's own state datagram (tof, h, vgx/vgy/vgz, yaw and when it came).
  TelloState tello;
};

/// One drone's decision and tracked state after a tick.
struct DroneStatus {
  DroneMode mode = DroneMode::off;
  Reason reason = Reason::none;
  bool retired = false;          // out of this flight (lands; the formation continues without it)
  bool airborne = false;         // telemetry says not landed
  bool pose_ok = false;          // an accepted pose no older than mocap_hover_timeout_s
  bool tracked = false;          // at least one accepted pose
  double mocap_age_s = 1e9;      // t - capture time of the last accepted pose
  Vec3 position = Vec3::Zero();  // last accepted pose
  Vec3 velocity = Vec3::Zero();  // low-passed finite-difference velocity (world, m/s)
  double yaw = 0.0;
  Vec3 hold_position = Vec3::Zero();  // where hold/stray mode holds it
  double hold_yaw = 0.0;
  Vec3 avoid_point = Vec3::Zero();  // keep_clear: the position of the drone to keep clear of
  Action action = Action::none;     // the latest wanted action...
  std::uint32_t action_seq = 0;     // ...and its sequence (incremented for each new request)
  std::uint64_t rejected_poses = 0;
  int suspect = -1;   // identity: the drone whose body rose instead of this one's (-1: none)
  Mismatch mismatch;  // telemetry_mismatch: what disagreed
};

enum class CommandKind : std::uint8_t { start, stop, formation, trajectory, hold, land, emergency };

/// An operator command, names already resolved by the caller.
struct Command {
  CommandKind kind = CommandKind::stop;
  int drone = -1;                  // land: the drone index, -1 = all
  double switch_duration_s = 0.0;  // formation: the planned transition's duration
};

/// Something worth a log line (collected per tick in fixed storage).
struct SupervisorEvent {
  // alert: an identity or telemetry check failed (reason says which; Supervisor::note says why)
  enum class Kind : std::uint8_t { fleet_state, drone_mode, pose_rejected, reseeded, alert } kind{};
  int drone = -1;
  FleetState from_state{}, to_state{};
  DroneMode mode{};
  Reason reason{};
};

class Supervisor {
 public:
  static constexpr std::size_t kMaxEvents = 64;  // events per step, besides 2 per drone
  /// Events one step can hold: a whole fleet changing mode at once (a start, a stop) and more.
  static constexpr std::size_t event_capacity(std::size_t drones) noexcept {
    return kMaxEvents + 2 * drones;
  }

  /// Not control-loop safe (allocates per-drone storage). `names` are used in refusal reasons.
  Supervisor(const SupervisorParams& params, std::vector<std::string> names, std::size_t leader);

  /// Replaces the thresholds (a reload); running state kept. Control-loop safe.
  void set_params(const SupervisorParams& p) noexcept { params_ = p; }
  const SupervisorParams& params() const noexcept { return params_; }

  /// The external leader reference's age (s; core::reference_age) for the coming step(), or < 0
  /// when the leader flies no external reference. A reference older than
  /// params.reference_timeout_s makes the leader lost (rule 5: hold, then land), like its mocap.
  /// Control-loop safe.
  void set_reference_age(double age_s) noexcept { reference_age_s_ = age_s; }

  /// True if `cmd` can be applied now; otherwise false with a reason written into `reason`
  /// (NUL-terminated, truncated). Nothing changes. Control-loop safe.
  bool check(const Command& cmd, std::span<char> reason) const noexcept;
  /// Applies a command that check() accepted (an unchecked one is ignored). Control-loop safe.
  void apply(const Command& cmd, double t) noexcept;

  /// One tick. `in` has one entry per drone (extra entries are ignored, missing ones keep the
  /// previous inputs). Control-loop safe.
  void step(std::span<const DroneInput> in, double t) noexcept;

  FleetState state() const noexcept { return state_; }
  /// Why the fleet is holding (leader_lost or operator_land... none = operator hold).
  Reason hold_reason() const noexcept { return hold_reason_; }
  std::size_t size() const noexcept { return drones_.size(); }
  std::size_t leader() const noexcept { return leader_; }
  const DroneStatus& drone(std::size_t i) const noexcept { return drones_[i].out; }
  /// The leader's trajectory clock (s): 0 while forming, advances while flying/switching,
  /// paused while holding.
  double trajectory_time() const noexcept { return traj_time_; }
  /// Time the current switch ends (valid in `switching`).
  double switch_end() const noexcept { return switch_end_; }
  /// Events of the last step()/apply() calls since the previous clear_events().
  std::span<const SupervisorEvent> events() const noexcept { return {events_.data(), n_events_}; }
  void clear_events() noexcept { n_events_ = 0; }
  std::uint64_t dropped_events() const noexcept { return dropped_events_; }
  /// What the identity or telemetry check found for drone i ("" if nothing), e.g. "uav1's
  /// takeoff raised uav2's body: swapped addresses or rigid bodies". Valid until the next start.
  const char* note(std::size_t i) const noexcept { return drones_[i].note; }
  /// Staggered takeoff: how many drones have been launched in this takeoff.
  std::size_t launched() const noexcept { return next_launch_; }
  /// A start with the leader already in the air (a remote leader joined in flight:
  /// core::follow_start in_flight): the leader, first in the takeoff order, counts as launched
  /// and verified (its body will not rise from where it is now; its takeoff was checked by the
  /// daemon that flies it), and the next drone launches at once. Call right after apply(start).
  /// False, nothing changed, unless the fleet is taking off with the leader the drone launched
  /// last and not yet verified (or the takeoff is not staggered: true, nothing to do).
  /// Control-loop safe.
  bool leader_already_up(double t) noexcept;

 private:
  struct Track {
    DroneStatus out;
    DroneInput in;
    bool have_input = false;
    double last_sample_seen = -1e18;  // sample_time_s of the last sample looked at
    double accepted_time = -1e18;     // capture time of the last accepted sample
    int streak = 0;                   // consecutive rejected samples agreeing with each other
    Vec3 streak_pos = Vec3::Zero();
    double streak_time = 0.0;
    double action_time = -1e18;  // when the current action was requested
    double stray_since = -1.0;   // < 0: not a stray
    bool link_was_lost = false;
    Reason retire_reason = Reason::none;
    DroneMode next_mode = DroneMode::off;  // decided this tick, committed after separation
    Reason next_reason = Reason::none;
    // Staggered takeoff and the identity check (supervisor_checks.cpp).
    double ground_z = 0.0;  // where the body sat at start
    int ground_tof_cm = 0;  // its tof then
    bool launched = false;  // its takeoff has been requested
    bool verified = false;  // its own body rose
    double launch_time = 0.0;
    bool mismatch = false;  // telemetry mismatch latched (hover until land/stop)
    TelemetryCheck check;
    char note[104] = {};
  };

  void ingest(std::size_t i, const DroneInput& in, double t) noexcept;
  bool plausible(const Vec3& from, double from_t, const Vec3& to, double to_t) const noexcept;
  void drone_rules(std::size_t i, double t) noexcept;
  void fleet_rules(double t) noexcept;
  void decide(std::size_t i, double t) noexcept;
  void separation() noexcept;
  void set_state(FleetState s, double t, Reason why = Reason::none) noexcept;
  void set_mode(std::size_t i, DroneMode m, Reason r, double t) noexcept;
  void want(std::size_t i, Action a, double t) noexcept;
  void retire(std::size_t i, Reason r) noexcept;
  void push_event(const SupervisorEvent& e) noexcept;
  bool airborne_state() const noexcept;
  // supervisor_checks.cpp
  void begin_takeoff(double t) noexcept;
  void launch_next(double t) noexcept;
  bool risen(std::size_t i) const noexcept;
  bool telemetry_up(std::size_t i) const noexcept;
  void identity_failed(std::size_t i, int other, double t) noexcept;
  void takeoff_rules(double t) noexcept;
  void telemetry_rules(double t) noexcept;
  void alert(std::size_t i, Reason r) noexcept;

  SupervisorParams params_;
  std::vector<std::string> names_;
  std::size_t leader_;
  std::vector<Track> drones_;
  NeighbourGrid near_;              // separation(): who is near whom, rebuilt each step
  std::vector<std::size_t> order_;  // the takeoff order: the leader, then config order
  std::size_t next_launch_ = 0;     // order_[0..next_launch_) are launched
  double last_launch_t_ = 0.0;      // the takeoff timeout counts from the latest launch
  FleetState state_ = FleetState::idle;
  FleetState resume_state_ = FleetState::flying;  // where a leader-lost hold returns to
  Reason hold_reason_ = Reason::none;
  double state_since_ = 0.0;
  double last_t_ = 0.0;
  bool stepped_ = false;
  double traj_time_ = 0.0;
  double reference_age_s_ = -1.0;  // < 0: no external reference
  double switch_end_ = 0.0;
  std::vector<SupervisorEvent> events_;
  std::size_t n_events_ = 0;
  std::uint64_t dropped_events_ = 0;
};

}  // namespace skein::core
