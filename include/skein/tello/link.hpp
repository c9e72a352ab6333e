// One drone's SDK link as a pure state machine: handshake, one outstanding command with a
// timeout, stale-reply rejection, harmless-only retries, preempting land/emergency, rc streaming,
// keepalive, liveness and flight-status inference. Driven by injected time (CLOCK_MONOTONIC ns)
// and a Transport; no sockets, threads or clocks of its own, so tests run it on a fake clock.
// A Link is used by ONE thread (FleetIo's I/O thread). None of its methods allocate, lock, log or
// block (they are safe on a real-time thread), but the control loop never calls them directly:
// it goes through FleetIo's mailboxes.
//
// Decisions (facts: ../shared/reference/tello-sdk.md):
// - Keepalive: after keepalive_s without any datagram sent, `battery?` (every firmware answers it,
//   it refreshes the battery figure and its reply proves the link); while a long command
//   (takeoff/land) is outstanding, `rc 0 0 0 0` instead (no reply, so no confusion with the
//   outstanding reply). rc streaming counts as traffic. (`keepalive` itself is SDK 3.0 only.)
// - Stale replies: UDP replies carry no id. A reply must FIT the outstanding command (ok/error for
//   control commands, a value for queries). After a timeout no new command is sent for a guard
//   interval (command_timeout_s), so a late reply finds nothing outstanding and is discarded; a
//   command displaced by a preempting land/emergency is remembered until its own deadline (a
//   takeoff/land: the long one; the send guard stays command_timeout_s) and the first fitting
//   reply inside it is discarded as its late reply. Land completion is confirmed by
//   telemetry (on the ground) when state is flowing, so a mistaken "ok" cannot end a landing early.
// - Retries (after the guard): `command` (fast `retries` times, then every slow_retry), `land`,
//   `emergency`, `stop` and `battery?` up to `retries`; `takeoff` only while telemetry still shows
//   the drone on the ground (if it is airborne the takeoff is taken as done). Never a relative
//   move.
// - `emergency` gets NO reply on real drones (DJITelloPy#125, dji-sdk/Tello-Python#85; the
//   reference): it is done when sent (result ok at once), nothing waits on it, and an `ok` some
//   firmware may still send is remembered as its late reply for command_timeout_s and discarded
//   (never taken for the next command's). The drone then counts as falling (flight `landing`)
//   until fresh telemetry shows the ground (`landed`). Still airborne in fresh telemetry, or no
//   fresh telemetry at all (unknown, never "down"), emergency_check_ns after it was sent (the
//   firmware drops commands, below): sent again, up to `retries`; never waited on. Retries spent
//   without telemetry: it stays `landing` (the supervisor decides).
// - takeoff keeps the firmware busy for 5-7 s and it answers `error` to a land meanwhile (issue
//   12, the reference's "One non-rc command at a time"): a land requested during an outstanding
//   takeoff is held and sent once the takeoff answers or times out (or the link is lost);
//   emergency never waits.
// - A land with no reply that fresh telemetry land_check_ns after it was sent shows neither
//   descending (land_descent_cm) nor down was dropped: sent again, up to `retries`.
// - A takeoff with no reply that fresh telemetry takeoff_check_ns after it was sent shows on the
//   ground with its motors never started (the state's motor time unchanged) was dropped: sent
//   again, up to `retries` (without this a lost takeoff waits takeoff_timeout, 20 s, and then a
//   5-7 s takeoff: past the supervisor's takeoff deadline).
// - Round-trip samples leave out takeoff/land (their reply comes when the manoeuvre ends).
// - A refused `land` (`error ...`, e.g. `error Not joystick`) is retried (land is harmless to
//   repeat, the reference's "Several drones"), up to `retries`, each after the command gap; one
//   whose reply is lost is retried after its timeout and the guard. Errors are classified
//   (sdk.hpp ErrorKind) into ActionStatus::error_kind.
// - Spacing: every non-rc command (handshake, keepalive, queued actions, retries, preempting
//   land/emergency) goes out at least min_command_gap_ns after the previous non-rc command: the
//   firmware drops a command sent closer than ~0.1 s after the previous one (the reference's
//   "Timing rules"; the 120 ms default adds margin for jitter). land/emergency preempt at once when
//   the gap allows, else at the first tick after it; they ignore the late-reply guard, nothing else
//   does.
// - rc is not sent before SDK mode, nor while a land/emergency is outstanding or landing.
// - Link lost (no reply or state for link_timeout_s): SDK mode is assumed gone and the handshake
//   restarts (a rebooted drone needs `command` again; sending it to a live drone is harmless).
//   A land/emergency outstanding at the loss is displaced and queued again; while out of SDK mode
//   it is sent with the ordinary command timeout (a drone out of SDK mode answers nothing but
//   `command`) and alternates with `command` probes, so a rebooted drone is re-linked at once
//   instead of after the long land timeout and its retries.
// - Identity (issue 13): with LinkParams::identify, after each successful handshake the link asks
//   `sn?`, `sdk?` and `wifi?` once each (up to `retries` times each when unanswered), through the
//   same one-outstanding-command machinery and spacing. A query goes only when nothing is queued
//   or urgent and the drone is not taking off or landing: an action request always wins, a query
//   waits (land/emergency preempt it like any command). `sn?` answers a bare alphanumeric serial;
//   `sdk?` "20"/"30" (sdk_version 20/30), a plain Tello answers `unknown command: sdk?` (13: SDK
//   1.3); `wifi?` the SNR. identity_done() once every query was answered or gave up.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "skein/core/action.hpp"
#include "skein/core/drone_link.hpp"
#include "skein/core/rc.hpp"
#include "skein/tello/options.hpp"
#include "skein/tello/sdk.hpp"

namespace skein::tello {

using core::Action;        // the one action enum (core/action.hpp)
using core::FlightStatus;  // the link decides them; the supervisor acts on them
using core::LinkState;
enum class ActionResult : std::uint8_t { none, pending, ok, error, timeout };

std::string_view action_name(Action a) noexcept;
std::string_view action_result_name(ActionResult r) noexcept;

/// The last requested action and its outcome (error text truncated, NUL-terminated).
struct ActionStatus {
  std::uint32_t seq = 0;
  Action action = Action::none;
  ActionResult result = ActionResult::none;
  ErrorKind error_kind = ErrorKind::none;  // what the drone's error reply said (result error)
  std::uint8_t attempts = 0;               // datagrams sent for it (1 + retries)
  char error[40] = {};
};

/// How well a drone's link works (measured by Link, no allocation; fixed-size windows).
struct LinkQuality {
  // Valid state datagrams per second over the last kStateWindowNs (the firmware sends a fixed
  // ~10 Hz, the reference's "Ports and roles").
  double state_hz = 0;
  // Commands that expect a reply (all but rc and emergency) that timed out without a fitting
  // one, in % of the last kLossWindow such commands (window = how many there were so far);
  // `lost`/`answered` count since start.
  double lost_pct = 0;
  std::uint32_t window = 0;
  std::uint64_t lost = 0, answered = 0;
  // Command -> fitting reply round trip over the last kRttSamples replies; -1 before the first.
  double rtt_p50_ms = -1, rtt_p99_ms = -1;
  std::uint32_t rtt_samples = 0;
  std::uint64_t garbage = 0;  // reply datagrams that were garbage (0xCC, 0xFF, ...), ignored

  static constexpr std::int64_t kStateWindowNs = 2'000'000'000;
  static constexpr std::uint32_t kLossWindow = 32;
  static constexpr std::size_t kRttSamples = 64;
};

/// Where a Link's datagrams go (the UDP socket in FleetIo, a recorder in tests).
class Transport {
 public:
  virtual ~Transport() = default;
  virtual void send(std::string_view datagram) = 0;
};

struct LinkParams {
  std::int64_t command_timeout_ns = 1'000'000'000;
  std::int64_t takeoff_timeout_ns = 20'000'000'000;  // takeoff and land
  int retries = 3;
  std::int64_t slow_retry_ns = 5'000'000'000;  // handshake pace after `retries` failures
  std::int64_t keepalive_ns = 5'000'000'000;
  std::int64_t link_timeout_ns = 3'000'000'000;
  // Drones drop commands closer than ~0.1 s (the reference's "Timing rules"); 20 ms of margin
  // for scheduling and Wi-Fi jitter.
  std::int64_t min_command_gap_ns = 120'000'000;
  int airborne_tof_cm = 30;                         // tof above this (or h > 0): airborne
  int grounded_samples = 5;                         // on-ground state samples before "landed"
  int airborne_samples = 2;                         // airborne samples before "found flying"
  std::int64_t emergency_check_ns = 2'000'000'000;  // still airborne this long after: resend
  // A land not answered and not seen descending (or down) in fresh telemetry this long after it
  // was sent was dropped by the firmware: sent again (within retries).
  std::int64_t land_check_ns = 1'500'000'000;
  int land_descent_cm = 10;  // height drop since the land was sent that counts as descending
  // A takeoff not answered whose fresh telemetry this long after it was sent still shows the
  // motors stopped (motor time unchanged) and the drone on the ground never reached the drone:
  // sent again (within retries). Motors spin from the first second of a takeoff.
  std::int64_t takeoff_check_ns = 3'000'000'000;
  // Ask sn?/sdk?/wifi? after each handshake (see the header). Off by default so the tests of the
  // other rules see only their own datagrams; LinkParams::from (FleetIo) turns it on.
  bool identify = false;

  /// From FleetIo's options (seconds -> ns; retries clamped to 0..100). Not control-loop code.
  static LinkParams from(const FleetOptions& o);
};

struct LinkCounters {
  std::uint64_t tx = 0, rx = 0, garbage = 0, stale_replies = 0, timeouts = 0, bad_state = 0;
  std::uint64_t rc_sent = 0, handshakes = 0;
};

class Link {
 public:
  Link(Transport& transport, const LinkParams& params) noexcept;

  /// Drives timeouts, retries, handshake, the next queued command, a pending rc, keepalive.
  void tick(std::int64_t now_ns) noexcept;
  /// Latest-value rc; sent by the next tick() (no reply expected, never waits).
  void set_rc(const core::Rc& rc) noexcept;
  /// Drops a pending, unsent rc (stream off).
  void clear_rc() noexcept { rc_pending_ = false; }
  /// Requests an action; land and emergency are sent at once (preempting what is outstanding;
  /// a land waits for an outstanding takeoff),
  /// others queue behind the outstanding command (a newer request replaces a queued one). The
  /// result is readable through action_status(). False (and nothing changes) for Action::none.
  bool request(Action a, std::uint32_t seq, std::int64_t now_ns) noexcept;
  /// A datagram from the drone to our command port.
  void on_reply(std::string_view bytes, std::int64_t now_ns) noexcept;
  /// A datagram from the drone to our state port.
  void on_state(std::string_view bytes, std::int64_t now_ns) noexcept;

  LinkState link_state() const noexcept { return link_; }
  FlightStatus flight() const noexcept { return flight_; }
  bool sdk_mode() const noexcept { return sdk_mode_; }
  /// The drone was seen airborne while we believed it landed (e.g. at daemon start).
  bool found_flying() const noexcept { return found_flying_; }
  bool has_state() const noexcept { return has_state_; }
  const StateSample& last_state() const noexcept { return state_; }
  int battery() const noexcept { return battery_; }  // -1 until known
  std::int64_t last_state_ns() const noexcept { return last_state_ns_; }
  /// When the current state stream began: the first datagram after none, or after a gap of at
  /// least LinkQuality::kStateWindowNs (0: never). state_hz counts over the window; a younger
  /// stream has only existed this long of it.
  std::int64_t state_since_ns() const noexcept { return state_since_ns_; }
  std::int64_t last_reply_ns() const noexcept { return last_reply_ns_; }
  const ActionStatus& action_status() const noexcept { return status_; }
  const LinkCounters& counters() const noexcept { return counters_; }
  /// The link-quality figures at `now` (state rate window ends at now). No allocation.
  LinkQuality quality(std::int64_t now_ns) const noexcept;
  /// The serial the drone reported to `sn?` since the last handshake ("" until then; NUL-
  /// terminated, 1..32 letters/digits).
  const char* serial() const noexcept { return serial_; }
  /// sdk? as a number: 20, 30; 13 for a plain Tello (unknown command); -1 unknown.
  int sdk_version() const noexcept { return sdk_version_; }
  /// wifi? (SNR); -1 unknown.
  int wifi_snr() const noexcept { return wifi_snr_; }
  /// Every identity query since the last handshake answered or given up (false without
  /// LinkParams::identify or before the handshake).
  bool identity_done() const noexcept { return sdk_mode_ && p_.identify && ident_next_ >= 3; }
  /// True while a non-rc command awaits its reply.
  bool busy() const noexcept { return out_.active; }

 private:
  struct Outstanding {
    bool active = false;
    Command cmd = Command::command;
    Action action = Action::none;  // none: not an operator action (handshake, keepalive)
    std::uint32_t seq = 0;
    int attempt = 0;
    std::int64_t deadline = 0;
    std::int64_t sent = 0;
  };
  struct Queued {
    bool active = false;
    Action action = Action::none;
    std::uint32_t seq = 0;
    int attempt = 0;
  };
  struct Recent {  // a command that ended without its reply (timed out or displaced)
    bool active = false;
    Command cmd = Command::command;
    std::int64_t until = 0;  // its first fitting reply before this is its late reply
    std::int64_t guard = 0;  // no queued command goes out before this
  };

  void send_command(Command c, Action a, std::uint32_t seq, int attempt, std::int64_t now) noexcept;
  void send_urgent(std::int64_t now) noexcept;
  bool send_identity_query(std::int64_t now) noexcept;
  void start_identity() noexcept;
  void on_identity_reply(Command c, const Reply& r) noexcept;
  void check_emergency(std::int64_t now) noexcept;
  void check_land(std::int64_t now) noexcept;
  void check_takeoff(std::int64_t now) noexcept;
  bool long_check_due(Command c, std::int64_t check_ns, int ref, std::int64_t now) const noexcept;
  void resend_outstanding(std::int64_t now) noexcept;
  void record_outcome(bool answered, std::int64_t rtt_ns, bool rtt_sample) noexcept;
  bool land_held() const noexcept;
  int height_cm() const noexcept;
  bool gap_ok(std::int64_t now) const noexcept;
  void send_raw(std::string_view d, std::int64_t now) noexcept;
  void on_timeout(std::int64_t now) noexcept;
  void complete(const Reply& r, std::int64_t now) noexcept;
  void finish_action(std::uint32_t seq, Action a, ActionResult res,
                     std::string_view error) noexcept;
  void displace(std::int64_t now, bool own_timeout = true) noexcept;
  void update_liveness(std::int64_t now) noexcept;
  void update_flight_from_state(std::int64_t now) noexcept;
  bool airborne() const noexcept;
  bool state_fresh(std::int64_t now) const noexcept;
  bool may_send_command(std::int64_t now) const noexcept;

  Transport& tx_;
  LinkParams p_;
  LinkState link_ = LinkState::connecting;
  FlightStatus flight_ = FlightStatus::landed;
  bool sdk_mode_ = false;
  bool found_flying_ = false;
  bool ever_heard_ = false;
  bool has_state_ = false;
  std::int64_t state_since_ns_ = 0;
  bool land_acked_ = false;  // "ok" to land seen; waiting for telemetry to show the ground
  StateSample state_;
  int battery_ = -1;
  int grounded_count_ = 0;
  int airborne_count_ = 0;
  int handshake_failures_ = 0;
  std::int64_t next_handshake_ = 0;
  std::int64_t last_tx_ = 0;
  bool sent_anything_ = false;
  std::int64_t last_cmd_tx_ = 0;
  Command last_cmd_ = Command::command;
  bool sent_command_ = false;
  std::int64_t land_acked_ns_ = 0;
  int land_ref_cm_ = -1;          // height when the outstanding land was sent (-1: unknown)
  int takeoff_ref_motor_s_ = -1;  // motor time when the outstanding takeoff was sent (-1: unknown)
  std::int64_t last_rx_ = 0;
  std::int64_t last_state_ns_ = 0;
  std::int64_t last_reply_ns_ = 0;
  Outstanding out_;
  Queued queued_;
  Queued urgent_;           // a land/emergency (or its retry) waiting only for the command gap
  bool emergency_ = false;  // an emergency was sent and the drone is not yet seen down
  std::int64_t emergency_ns_ = 0;
  int emergency_attempt_ = 0;
  std::uint32_t emergency_seq_ = 0;
  // Link quality (fixed storage).
  std::int64_t state_times_[64] = {};
  std::size_t state_head_ = 0, state_count_ = 0;
  std::uint32_t outcome_bits_ = 0;  // bit i: the i-th most recent command was lost
  std::uint32_t outcome_count_ = 0;
  std::uint64_t lost_ = 0, answered_ = 0;
  std::int32_t rtt_us_[LinkQuality::kRttSamples] = {};
  std::size_t rtt_head_ = 0, rtt_count_ = 0;
  // Identity queries: index of the next one (0 sn?, 1 sdk?, 2 wifi?, 3 done) and its attempts.
  int ident_next_ = 3;
  int ident_attempts_ = 0;
  char serial_[kMaxSerial + 1] = {};
  int sdk_version_ = -1;
  int wifi_snr_ = -1;
  bool probe_due_ = false;  // out of SDK mode with a land/emergency queued: `command` goes next
  Recent recent_;
  bool rc_pending_ = false;
  core::Rc rc_;
  bool sticks_held_ = false;  // the last rc sent was not neutral (the firmware still flies it)
  ActionStatus status_;
  LinkCounters counters_;
};

}  // namespace skein::tello
