// The remote leader (issue 15, several daemons): a follower daemon (B) whose drones follow a
// leader flown by another daemon (A). A publishes the leader's state on <ns>/leader/share
// (skein_msgs/LeaderShare); B's DDS bridge turns each sample into a RemoteLeaderSample and hands
// it to B's loop through one rt::Seqlock. B's loop treats the remote leader as one more drone of
// its supervisor that it never commands (index = its drone count), so every rule holds as it is:
//  - the formation law (eq. 1-6) follows the remote leader's pose, velocity and acceleration,
//    extrapolated to when the rc acts (remote_leader_state);
//  - its age is a mocap age: the sample's capture time, carried across daemons as "this old when
//    A sent it" plus B's receive time (no shared clock needed), so a share that stops (A killed,
//    the link cut) is a leader mocap loss: rule 5, hold after leader_hold_timeout_s, land after
//    leader_land_timeout_s;
//  - the fleet state follows A (follow_fleet): A takes off -> B starts; A lands -> B lands.
// Pure functions on plain values; control-loop safe.
#pragma once

#include <cstdint>

#include "skein/core/cross_switch.hpp"
#include "skein/core/predictor.hpp"
#include "skein/core/supervisor.hpp"

namespace skein::core {

/// One leader-share sample as it crosses into B's loop (rt::Seqlock payload). Trivially copyable.
struct RemoteLeaderSample {
  double position[3] = {0, 0, 0};       // world (Z-up), m: the leader's latest mocap sample
  double yaw = 0;                       // rad
  double velocity[3] = {0, 0, 0};       // m/s (A's supervisor's estimate)
  double acceleration[3] = {0, 0, 0};   // m/s^2 (A's trajectory reference; 0 when not tracking)
  double trajectory_time = 0;           // s, A's trajectory clock
  FleetState fleet = FleetState::idle;  // A's fleet state
  FlightStatus flight = FlightStatus::landed;  // A's leader's flight status (its telemetry)
  bool leader_tracked = false;                 // A has an accepted, fresh pose of it
  char formation[48] = {};                     // A's active formation
  std::int64_t age_at_send_ns = 0;     // A's send time - the pose's capture time (A's clock)
  std::int64_t source_capture_ns = 0;  // the capture time on A's CLOCK_MONOTONIC (latency)
  std::int64_t receive_ns = 0;         // B's CLOCK_MONOTONIC arrival; 0 = none received yet
  std::uint32_t seq = 0;               // A's sequence number
  char source[32] = {};                // A's dds.daemon_id
  SharedSwitch sw;                     // A's formation switch across daemons (id 0: none)
  std::size_t n_followers = 0;         // A's own followers (none: A lists no follower daemon)
  FollowerDrone follower[kMaxDaemonDrones] = {};  // leader frame: where each is, its slot
  std::size_t followers_total = 0;  // A's drones (its leader too): more than n_followers -> the
                                    // share does not carry them all (a late join holds)
};

/// The sample's capture time on B's clock (s): its arrival minus its age when A sent it (the
/// transport's own delay counts as age: the rules see a pose as old as it is, or older).
double remote_sample_time(const RemoteLeaderSample& s) noexcept;

/// A shared switch's start on B's clock (s): the share's capture time on B's clock plus the
/// switch's start offset from it. Control-loop safe.
double shared_start_time(const RemoteLeaderSample& s) noexcept;

/// The remote leader as one supervisor input: connected and tracked while samples come (none
/// yet: no sample, link connecting), A's leader's flight status, battery unknown (100), no Tello
/// telemetry (the in-flight telemetry check compares nothing). Control-loop safe.
DroneInput remote_leader_input(const RemoteLeaderSample& s) noexcept;

/// The remote leader's state at t_to (s, B's clock): the sample extrapolated at its velocity and
/// acceleration (at most kMaxRemoteExtrapolation_s ahead; none for t_to before the sample).
/// Control-loop safe.
inline constexpr double kMaxRemoteExtrapolation_s = 0.5;
KinematicState remote_leader_state(const RemoteLeaderSample& s, double t_to) noexcept;

/// What B's fleet does about A's fleet state (B's own state `b`); `fresh`: the share is not
/// stale (a stale one is rule 5's, not this one's).
enum class FollowFleet : std::uint8_t { none, start, land };
/// start: A is taking off, forming, flying or switching and B is idle or landed. land: A is
/// idle, landing, landed or in emergency and B is airborne (taking off .. holding). Else none
/// (A holding: B's followers hold their slots around the held leader). Control-loop safe.
FollowFleet follow_fleet(FleetState a, FleetState b, bool fresh) noexcept;

/// How B's start joins A's flight (B started late, or restarted, while A flies: a late join).
///  - none: follow_fleet(a, b, fresh) is not `start`; or A's leader is landing (A's fleet is
///    about to land: nothing to join).
///  - with_takeoff: A's leader is still on the ground (`leader` landed, A taking off): B's
///    staggered takeoff begins with the leader's, whose body rise B checks like a drone's own.
///  - in_flight: A's leader is taking off or flying: its takeoff and its body's rise are A's
///    to check (A commands it; B sees it through the share, from wherever it is now, and a
///    body already up cannot rise), so it counts as up in B's staggered takeoff
///    (Supervisor::leader_already_up) and B's drones launch at once. Each
///    takes off where it stands (straight up: the takeoff is the Tello's own vertical climb),
///    the fleet goes forming when all are up, and the form-up paths (planned in A's leader
///    frame from where each drone is then, collision-checked) bring them to their slots
///    around the moving leader; then the formation law (eq. 1-6) as in any flight.
/// Control-loop safe.
enum class FollowStart : std::uint8_t { none, with_takeoff, in_flight };
FollowStart follow_start(FleetState a, FlightStatus leader, FleetState b, bool fresh) noexcept;

/// No rejoin after a lost leader: B's fleet, held and landed by rule 5 (the share stopped: A
/// killed, the link cut), must not take off again into the same flight on its own when the
/// share comes back (nobody decided it; the cause may come back with it). The latch, per tick:
/// set while B holds for the lost leader (`b` holding, `b_hold` leader_lost); cleared when B
/// resumes in time (`b` forming, flying or switching) or when a fresh share says A's fleet is
/// down (idle, landing, landed, emergency: that flight is over, the next one is joined as
/// usual); else kept. While it is set, B does not start (follow_start is not asked).
/// Control-loop safe.
bool rejoin_latch(bool latched, FleetState a, bool fresh, FleetState b, Reason b_hold) noexcept;

}  // namespace skein::core
