// Over 500 lines on purpose: one state machine (queue, outstanding command, reply matching,
// takeoff/land/emergency rules, quality windows) whose rules read each other's state; split, each
// half would need the other's private members.
// One drone's SDK link (see link.hpp for the decisions). No method allocates, locks, logs or
// blocks; all run on FleetIo's I/O thread (or a test's fake clock).
#include "skein/tello/link.hpp"

#include "skein/core/enum_names.hpp"
#include "skein/core/names.hpp"

#include <algorithm>
#include <bit>
#include <climits>
#include <cmath>
#include <cstring>
#include <iterator>

namespace skein::tello {
namespace {

std::int64_t seconds_to_ns(double s, std::int64_t fallback) noexcept {
  if (!std::isfinite(s) || s <= 0.0) return fallback;
  return static_cast<std::int64_t>(std::llround(std::min(s, 1e6) * 1e9));
}

bool fits(Command c, const Reply& r) noexcept {
  if (r.kind == ReplyKind::error || r.kind == ReplyKind::unknown_command) return true;
  return is_query(c) ? r.kind == ReplyKind::value : r.kind == ReplyKind::ok;
}

Command command_of(Action a) noexcept {
  switch (a) {
    case Action::takeoff:
      return Command::takeoff;
    case Action::land:
      return Command::land;
    case Action::emergency:
      return Command::emergency;
    default:
      return Command::stop;
  }
}

}  // namespace

namespace {
constexpr core::EnumNames<ActionResult, 5> kActionResultNames{{
    {ActionResult::none, "none"},
    {ActionResult::pending, "pending"},
    {ActionResult::ok, "ok"},
    {ActionResult::error, "error"},
    {ActionResult::timeout, "timeout"},
}};
static_assert(core::covers(kActionResultNames, ActionResult::timeout));
}  // namespace

// One Action since #16: its names are core's table (core/names.hpp).
std::string_view action_name(Action a) noexcept {
  return core::name_of(core::kActionNames, a);
}

std::string_view action_result_name(ActionResult r) noexcept {
  return core::name_of(kActionResultNames, r);
}

LinkParams LinkParams::from(const FleetOptions& t) {
  LinkParams p;
  p.command_timeout_ns = seconds_to_ns(t.command_timeout_s, p.command_timeout_ns);
  p.takeoff_timeout_ns = seconds_to_ns(t.takeoff_timeout_s, p.takeoff_timeout_ns);
  p.retries = std::clamp(t.retries, 0, 100);
  p.keepalive_ns = seconds_to_ns(t.keepalive_s, p.keepalive_ns);
  p.link_timeout_ns = seconds_to_ns(t.link_timeout_s, p.link_timeout_ns);
  p.slow_retry_ns = std::max(p.slow_retry_ns, p.command_timeout_ns);
  p.identify = true;
  return p;
}

Link::Link(Transport& transport, const LinkParams& params) noexcept : tx_(transport), p_(params) {}

// ---- sending ----------------------------------------------------------------------------------

void Link::send_raw(std::string_view d, std::int64_t now) noexcept {
  tx_.send(d);
  ++counters_.tx;
  last_tx_ = now;
  sent_anything_ = true;
}

void Link::send_command(Command c, Action a, std::uint32_t seq, int attempt,
                        std::int64_t now) noexcept {
  // Out of SDK mode only `command` is answered: a long wait for a land's "ok" would only delay
  // the next handshake (the land is retried, alternating with `command`, see tick()).
  const bool long_cmd = (c == Command::takeoff || c == Command::land) && sdk_mode_;
  if (c == Command::emergency) {
    // No reply on real drones (see link.hpp): done when sent, nothing outstanding; a late "ok"
    // from firmware that does answer is its late reply, discarded.
    // A displaced takeoff/land's longer record stays (both fit the same ok/error replies).
    if (!recent_.active || recent_.until < now + p_.command_timeout_ns || is_query(recent_.cmd))
      recent_ = Recent{true, c, now + p_.command_timeout_ns, now + p_.command_timeout_ns};
    emergency_ = true;
    emergency_ns_ = now;
    emergency_attempt_ = attempt;
    emergency_seq_ = seq;
    flight_ = FlightStatus::landing;  // falling: telemetry tells when it is down
    land_acked_ = true;
    land_acked_ns_ = now;
  } else {
    out_ = Outstanding{
        true, c, a, seq, attempt, now + (long_cmd ? p_.takeoff_timeout_ns : p_.command_timeout_ns),
        now};
  }
  if (a != Action::none && status_.seq == seq && status_.action == a)
    status_.attempts = static_cast<std::uint8_t>(std::min(attempt + 1, 255));
  last_cmd_tx_ = now;
  last_cmd_ = c;
  sent_command_ = true;
  if (c == Command::command) ++counters_.handshakes;
  if (c == Command::takeoff) {
    flight_ = FlightStatus::taking_off;
    takeoff_ref_motor_s_ =
        state_fresh(now) && state_.has(StateField::time) && !airborne() ? state_.time : -1;
  }
  if (c == Command::land) {
    flight_ = FlightStatus::landing;
    land_acked_ = false;
    land_ref_cm_ = state_fresh(now) ? height_cm() : -1;
    // The firmware keeps flying the last rc until another arrives, and no rc follows a land. So
    // the sticks go to neutral first: a land lost on the way leaves the drone hovering (and
    // check_land resends it), never drifting on the last stick -- down to the floor with its
    // motors on, which would read as landed.
    if (sticks_held_) {
      send_raw(encode_rc(core::Rc{}).view(), now);
      sticks_held_ = false;
    }
  }
  send_raw(command_text(c), now);
  if (c == Command::emergency) finish_action(seq, a, ActionResult::ok, {});
}

bool Link::gap_ok(std::int64_t now) const noexcept {
  return !sent_command_ || now - last_cmd_tx_ >= p_.min_command_gap_ns;
}

bool Link::may_send_command(std::int64_t now) const noexcept {
  if (recent_.active && now < recent_.guard) return false;  // guard: let a late reply drain
  return gap_ok(now);
}

// S1: the firmware is busy during the 5-7 s takeoff and refuses a land with `error` (issue 12,
// the reference's "One non-rc command at a time"): a land requested meanwhile waits for the
// takeoff's reply or timeout instead of preempting it. An emergency never waits.
bool Link::land_held() const noexcept {
  return urgent_.active && urgent_.action == Action::land && out_.active &&
         out_.cmd == Command::takeoff;
}

void Link::send_urgent(std::int64_t now) noexcept {
  if (!urgent_.active || !gap_ok(now) || land_held()) return;
  const Queued u = urgent_;
  urgent_.active = false;
  displace(now);  // whatever went out meanwhile (a keepalive) is preempted too
  send_command(command_of(u.action), u.action, u.seq, u.attempt, now);
  probe_due_ = !sdk_mode_;
}

void Link::check_emergency(std::int64_t now) noexcept {
  if (!emergency_) return;
  if (flight_ == FlightStatus::landed) {
    emergency_ = false;
    return;
  }
  if (now - emergency_ns_ < p_.emergency_check_ns || urgent_.active) return;
  // Stale telemetry (an outage) means "unknown", never "down": resend within the budget and stay
  // falling until fresh telemetry shows the ground; the supervisor decides after that.
  const bool unknown = !state_fresh(now);
  if (!unknown && (!airborne() || last_state_ns_ <= emergency_ns_ + p_.emergency_check_ns / 2))
    return;
  // Still in the air in fresh telemetry long after the emergency: the firmware dropped it.
  if (emergency_attempt_ < p_.retries) {
    urgent_ = Queued{true, Action::emergency, emergency_seq_, emergency_attempt_ + 1};
    emergency_ns_ = now;  // wait again before the next check
  } else if (!unknown) {
    emergency_ = false;
    land_acked_ = false;
    flight_ = FlightStatus::flying;
  }
}

// S2: a land the firmware dropped gets no reply for takeoff_timeout; resend it (land is harmless
// to repeat, the reference's "Several drones"; a land that does nothing is reported in
// DJITelloPy#2) when fresh telemetry land_check_ns after it was
// sent shows it neither descending nor down. The same land stays outstanding (any fitting reply
// answers it: both mean the same).
void Link::check_land(std::int64_t now) noexcept {
  if (!long_check_due(Command::land, p_.land_check_ns, land_ref_cm_, now) ||
      out_.attempt >= p_.retries)
    return;
  if (!airborne() || height_cm() <= land_ref_cm_ - p_.land_descent_cm) return;  // it is landing
  resend_outstanding(now);
}

// The outstanding operator `c` (takeoff or land) was sent at least check_ns ago with a telemetry
// reference (ref >= 0), telemetry is fresh and has come since half that time, and the command gap
// allows a send: time to judge from telemetry whether the drone got it.
bool Link::long_check_due(Command c, std::int64_t check_ns, int ref,
                          std::int64_t now) const noexcept {
  return out_.active && out_.cmd == c && out_.action != Action::none && sdk_mode_ &&
         now - out_.sent >= check_ns && ref >= 0 && state_fresh(now) &&
         last_state_ns_ > out_.sent + check_ns / 2 && gap_ok(now);
}

// Sends the outstanding command again under the same record (any fitting reply answers both).
void Link::resend_outstanding(std::int64_t now) noexcept {
  const Outstanding o = out_;
  send_command(o.cmd, o.action, o.seq, o.attempt + 1, now);
}

// A takeoff the firmware dropped (UDP loss; a command inside the ~0.1 s window) gets no reply
// until takeoff_timeout. The state's `time` is the seconds the motors have run (the reference's
// state string): a drone that got the takeoff spins its motors at once, so fresh telemetry
// takeoff_check_ns later that shows it on the ground with the same motor time says the command
// never arrived. Sent again under the same outstanding record. A land held behind it (S1) goes
// instead: nothing is taking off, so nothing would answer.
void Link::check_takeoff(std::int64_t now) noexcept {
  if (!long_check_due(Command::takeoff, p_.takeoff_check_ns, takeoff_ref_motor_s_, now)) return;
  if (airborne() || !state_.has(StateField::time) || state_.time != takeoff_ref_motor_s_) return;
  if (land_held()) {
    displace(now, false);  // the held land goes now
    return;
  }
  if (out_.attempt >= p_.retries) return;  // the timeout decides
  resend_outstanding(now);
}

int Link::height_cm() const noexcept {
  if (state_.has(StateField::h)) return state_.h;
  return state_.has(StateField::tof) ? state_.tof : -1;
}

void Link::set_rc(const core::Rc& rc) noexcept {
  rc_ = rc;
  rc_pending_ = true;
}

void Link::tick(std::int64_t now) noexcept {
  update_liveness(now);
  if (out_.active && now >= out_.deadline) on_timeout(now);
  if (recent_.active && now >= recent_.until) recent_.active = false;
  check_emergency(now);
  send_urgent(now);
  check_land(now);
  check_takeoff(now);

  // A landing acknowledged by "ok" but not (yet) confirmed by telemetry (an emergency: see
  // check_emergency, never landed without telemetry).
  if (flight_ == FlightStatus::landing && land_acked_ && !out_.active && !emergency_) {
    if (!state_fresh(now)) {
      flight_ = FlightStatus::landed;
      land_acked_ = false;
    } else if (now - land_acked_ns_ >= p_.takeoff_timeout_ns) {
      flight_ = airborne() ? FlightStatus::flying : FlightStatus::landed;
      land_acked_ = false;
    }
  }

  if (!out_.active && may_send_command(now)) {
    const bool probe = queued_.active && !sdk_mode_ && probe_due_ && now >= next_handshake_ &&
                       (queued_.action == Action::land || queued_.action == Action::emergency);
    if (probe) {
      probe_due_ = false;
      send_command(Command::command, Action::none, 0, 0, now);
    } else if (queued_.active) {
      probe_due_ = !sdk_mode_;
      const Queued q = queued_;
      queued_.active = false;
      const bool needs_sdk = q.action == Action::takeoff || q.action == Action::stop;
      if (needs_sdk && !sdk_mode_) {  // the link went down while it waited
        finish_action(q.seq, q.action, ActionResult::error, "link not in SDK mode");
      } else if (q.action == Action::takeoff && q.attempt > 0 && state_fresh(now) && airborne()) {
        flight_ = FlightStatus::flying;  // a retry that is no longer needed: it is up
        finish_action(q.seq, q.action, ActionResult::ok, {});
      } else {
        send_command(command_of(q.action), q.action, q.seq, q.attempt, now);
      }
    } else if (!sdk_mode_) {
      if (now >= next_handshake_) send_command(Command::command, Action::none, 0, 0, now);
    } else if (send_identity_query(now)) {
      // an identity query went out (it also counts as traffic for the keepalive)
    } else if (now - last_tx_ >= p_.keepalive_ns) {
      send_command(Command::battery, Action::none, 0, 0, now);
    }
  }

  if (rc_pending_) {
    rc_pending_ = false;
    const bool landing_now =
        flight_ == FlightStatus::landing || urgent_.active ||
        (out_.active && (out_.cmd == Command::land || out_.cmd == Command::emergency));
    if (sdk_mode_ && !landing_now) {
      send_raw(encode_rc(rc_).view(), now);
      ++counters_.rc_sent;
      sticks_held_ = rc_.a != 0 || rc_.b != 0 || rc_.c != 0 || rc_.d != 0;
    }
  }

  // A long takeoff is outstanding: keep the 15 s auto-land at bay without a second command.
  if (out_.active && out_.cmd == Command::takeoff && sdk_mode_ && now - last_tx_ >= p_.keepalive_ns)
    send_raw(encode_rc(core::Rc{}).view(), now);
}

// ---- identity -------------------------------------------------------------------------------

namespace {
constexpr Command kIdentityQueries[3] = {Command::sn, Command::sdk, Command::wifi};

bool is_identity_query(Command c) noexcept {
  return c == Command::sn || c == Command::sdk || c == Command::wifi;
}
}  // namespace

void Link::start_identity() noexcept {
  if (!p_.identify) return;
  ident_next_ = 0;
  ident_attempts_ = 0;
  serial_[0] = '\0';
  sdk_version_ = -1;
  wifi_snr_ = -1;
}

// Called by tick() only when nothing is outstanding, queued or urgent and the gap allows.
bool Link::send_identity_query(std::int64_t now) noexcept {
  if (!p_.identify || ident_next_ >= 3 || urgent_.active) return false;
  if (flight_ == FlightStatus::taking_off || flight_ == FlightStatus::landing) return false;
  send_command(kIdentityQueries[ident_next_], Action::none, 0, ident_attempts_, now);
  return true;
}

void Link::on_identity_reply(Command c, const Reply& r) noexcept {
  if (c == Command::sn && r.kind == ReplyKind::value && is_serial(r.text)) {
    std::memcpy(serial_, r.text.data(), r.text.size());
    serial_[r.text.size()] = '\0';
  } else if (c == Command::sdk) {
    if (r.kind == ReplyKind::value && r.has_number && r.number > 0 && r.number < 1000)
      sdk_version_ = static_cast<int>(std::lround(r.number));
    else if (r.kind == ReplyKind::unknown_command)
      sdk_version_ = 13;  // SDK 1.3 (plain Tello) has no sdk?
  } else if (c == Command::wifi && r.kind == ReplyKind::value && r.has_number && r.number >= 0 &&
             r.number < 1000) {
    wifi_snr_ = static_cast<int>(std::lround(r.number));
  }
  ++ident_next_;  // answered (a value, an error or unknown command): the next query
  ident_attempts_ = 0;
}

// ---- actions ----------------------------------------------------------------------------------

void Link::finish_action(std::uint32_t seq, Action a, ActionResult res,
                         std::string_view error) noexcept {
  if (status_.seq != seq || status_.action != a) return;  // a newer request owns the status
  status_.result = res;
  const std::size_t n = std::min(error.size(), sizeof(status_.error) - 1);
  if (n > 0) std::memcpy(status_.error, error.data(), n);  // data() may be null when empty
  status_.error[n] = '\0';
}

void Link::displace(std::int64_t now, bool own_timeout) noexcept {
  if (!out_.active) return;
  // Keep an older control-command record over a query (a value reply never fits land anyway).
  // A displaced takeoff/land may still answer until its own (long) deadline; the send guard
  // stays the short one.
  const std::int64_t until = own_timeout ? std::max(out_.deadline, now + p_.command_timeout_ns)
                                         : now + p_.command_timeout_ns;
  if (!recent_.active || !is_query(out_.cmd))
    recent_ = Recent{true, out_.cmd, until, now + p_.command_timeout_ns};
  out_.active = false;
}

bool Link::request(Action a, std::uint32_t seq, std::int64_t now) noexcept {
  if (a == Action::none) return false;
  status_ = ActionStatus{seq, a, ActionResult::pending, {}};
  switch (a) {
    case Action::takeoff:
      if (flight_ == FlightStatus::flying || flight_ == FlightStatus::taking_off) {
        finish_action(seq, a, ActionResult::error, "already flying");
      } else if (flight_ == FlightStatus::landing) {
        finish_action(seq, a, ActionResult::error, "landing in progress");
      } else if (!sdk_mode_) {
        finish_action(seq, a, ActionResult::error, "link not in SDK mode");
      } else {
        queued_ = Queued{true, a, seq, 0};
      }
      return true;
    case Action::stop:
      if (!sdk_mode_)
        finish_action(seq, a, ActionResult::error, "link not in SDK mode");
      else
        queued_ = Queued{true, a, seq, 0};
      return true;
    case Action::land:
      if (out_.active && out_.cmd == Command::land) {  // already landing: adopt the new seq
        out_.seq = seq;
        return true;
      }
      if (urgent_.active && urgent_.action == Action::land) {
        urgent_.seq = seq;
        return true;
      }
      if (emergency_ || (urgent_.active && urgent_.action == Action::emergency)) {
        finish_action(seq, a, ActionResult::error, "emergency in progress");
        return true;
      }
      break;
    case Action::emergency:
      break;
    case Action::none:
      return false;
  }
  // land / emergency: preempt whatever is outstanding or queued; sent now (or after the command
  // gap), whatever the link state (a flying drone is never left without a path to land). A land
  // during an outstanding takeoff waits for it instead (land_held()).
  queued_.active = false;
  if (a == Action::land && out_.active && out_.cmd == Command::takeoff) {
    urgent_ = Queued{true, a, seq, 0};
    return true;
  }
  displace(now);
  urgent_ = Queued{true, a, seq, 0};
  send_urgent(now);
  return true;
}

void Link::on_timeout(std::int64_t now) noexcept {
  ++counters_.timeouts;
  record_outcome(false, 0, false);
  const Outstanding o = out_;
  out_.active = false;
  if (o.cmd == Command::command) {  // every "ok" to `command` means the same: no guard needed
    ++handshake_failures_;
    next_handshake_ = handshake_failures_ <= p_.retries ? now : now + p_.slow_retry_ns;
    return;
  }
  recent_ = Recent{true, o.cmd, now + p_.command_timeout_ns, now + p_.command_timeout_ns};
  if (is_identity_query(o.cmd) && sdk_mode_ && ident_next_ < 3 &&
      kIdentityQueries[ident_next_] == o.cmd && ++ident_attempts_ > p_.retries) {
    ++ident_next_;  // never answered: give up on this one
    ident_attempts_ = 0;
  }
  if (o.action == Action::none) return;  // a keepalive probe: the next one comes anyway

  const bool fresh = state_fresh(now);
  const bool air = fresh && airborne();
  switch (o.action) {
    case Action::takeoff:
      if (air) {  // the "ok" was lost; telemetry says it worked
        flight_ = FlightStatus::flying;
        finish_action(o.seq, o.action, ActionResult::ok, {});
        return;
      }
      if (!fresh) {  // cannot tell whether it is up: never take off blindly again
        flight_ = FlightStatus::landed;
        finish_action(o.seq, o.action, ActionResult::timeout, "no reply, no telemetry");
        return;
      }
      break;
    case Action::land:
    case Action::emergency:
      if (fresh && !air) {
        flight_ = FlightStatus::landed;
        finish_action(o.seq, o.action, ActionResult::ok, {});
        return;
      }
      break;
    default:
      break;
  }
  if (o.action == Action::takeoff && urgent_.active) {  // a held land goes instead of a retry
    flight_ = FlightStatus::landed;
    return;
  }
  if (o.attempt < p_.retries) {
    if (!queued_.active) queued_ = Queued{true, o.action, o.seq, o.attempt + 1};
    return;
  }
  if (o.action == Action::takeoff) flight_ = FlightStatus::landed;
  if (o.action == Action::land && air) flight_ = FlightStatus::flying;
  finish_action(o.seq, o.action, ActionResult::timeout, "no reply");
}

void Link::complete(const Reply& r, std::int64_t now) noexcept {
  const Outstanding o = out_;
  out_.active = false;
  // R4: takeoff/land replies come when the manoeuvre ends, seconds later (the reference: 5-7 s
  // for takeoff; DJITelloPy#31/#41 needed a longer takeoff timeout): not a round trip.
  record_outcome(true, now - o.sent, o.cmd != Command::takeoff && o.cmd != Command::land);
  const bool ok = r.kind == ReplyKind::ok;
  const std::string_view err = r.kind == ReplyKind::unknown_command ? "unknown command" : r.text;
  const bool fresh = state_fresh(now);
  switch (o.cmd) {
    case Command::command:
      if (ok) {
        if (handshake_failures_ > 0) {  // an earlier `command` may still answer
          const std::int64_t until = now + p_.command_timeout_ns;
          recent_ = Recent{true, Command::command, until, until};
        }
        sdk_mode_ = true;
        handshake_failures_ = 0;
        start_identity();
      } else {
        next_handshake_ = now + p_.command_timeout_ns;
      }
      return;
    case Command::takeoff:
      flight_ = ok || (fresh && airborne()) ? FlightStatus::flying : FlightStatus::landed;
      break;
    case Command::land:
      if (ok) {
        if (fresh && airborne()) {  // wait for telemetry to show the ground
          land_acked_ = true;
          land_acked_ns_ = now;
        } else {
          flight_ = FlightStatus::landed;
        }
      } else if (fresh && !airborne()) {
        flight_ = FlightStatus::landed;
      } else if (o.attempt < p_.retries && o.action != Action::none) {
        // Refused: retry after the command gap (harmless to repeat); still landing meanwhile.
        urgent_ = Queued{true, o.action, o.seq, o.attempt + 1};
        status_.error_kind = r.error;
        return;
      } else {
        flight_ = FlightStatus::flying;
      }
      break;
    default:
      if (is_query(o.cmd)) {
        if (is_identity_query(o.cmd) && ident_next_ < 3 && kIdentityQueries[ident_next_] == o.cmd)
          on_identity_reply(o.cmd, r);
        if (o.cmd == Command::battery && r.has_number && r.number >= 0 && r.number <= 100)
          battery_ = static_cast<int>(std::lround(r.number));
        return;
      }
      break;
  }
  if (o.action != Action::none) {
    finish_action(o.seq, o.action, ok ? ActionResult::ok : ActionResult::error, ok ? "" : err);
    if (!ok && status_.seq == o.seq && status_.action == o.action) status_.error_kind = r.error;
  }
  if (flight_ == FlightStatus::landed) found_flying_ = false;
}

// ---- receiving --------------------------------------------------------------------------------

void Link::on_reply(std::string_view bytes, std::int64_t now) noexcept {
  ++counters_.rx;
  ever_heard_ = true;
  last_rx_ = now;
  last_reply_ns_ = now;
  const Reply r = parse_reply(bytes);
  if (r.kind == ReplyKind::garbage) {
    ++counters_.garbage;  // never a reply: the outstanding command still waits for its own
  } else {
    const bool fits_out = out_.active && fits(out_.cmd, r);
    const bool fits_recent = recent_.active && now < recent_.until && fits(recent_.cmd, r);
    if (fits_out && !fits_recent) {
      complete(r, now);
    } else {
      ++counters_.stale_replies;
      if (fits_recent) recent_.active = false;  // that was its late reply
      // A late "ok" to `command` still proves SDK mode.
      if (!fits_out && !sdk_mode_ && r.kind == ReplyKind::ok && last_cmd_ == Command::command &&
          !out_.active) {
        sdk_mode_ = true;
        handshake_failures_ = 0;
        start_identity();
      }
    }
  }
  update_liveness(now);
}

void Link::on_state(std::string_view bytes, std::int64_t now) noexcept {
  ++counters_.rx;
  ever_heard_ = true;
  last_rx_ = now;
  StateSample s;
  if (!parse_state(bytes, s)) {
    ++counters_.bad_state;
    update_liveness(now);
    return;
  }
  state_ = s;
  // A stream after a gap as long as the rate window: none of its predecessor is in the window.
  if (!has_state_ || now - last_state_ns_ >= LinkQuality::kStateWindowNs) state_since_ns_ = now;
  has_state_ = true;
  last_state_ns_ = now;
  state_times_[state_head_] = now;
  state_head_ = (state_head_ + 1) % std::size(state_times_);
  state_count_ = std::min(state_count_ + 1, std::size(state_times_));
  if (s.has(StateField::bat) && s.bat >= 0 && s.bat <= 100) battery_ = s.bat;
  update_flight_from_state(now);
  update_liveness(now);
}

bool Link::airborne() const noexcept {
  return (state_.has(StateField::h) && state_.h > 0) ||
         (state_.has(StateField::tof) && state_.tof > p_.airborne_tof_cm);
}

bool Link::state_fresh(std::int64_t now) const noexcept {
  return has_state_ && now - last_state_ns_ < p_.link_timeout_ns;
}

void Link::update_flight_from_state(std::int64_t now) noexcept {
  if (!state_.has(StateField::h) && !state_.has(StateField::tof)) return;
  const bool air = airborne();
  if (air) {
    ++airborne_count_;
    grounded_count_ = 0;
  } else {
    ++grounded_count_;
    airborne_count_ = 0;
  }
  switch (flight_) {
    case FlightStatus::landed:
      if (air && airborne_count_ >= p_.airborne_samples) {
        flight_ = FlightStatus::flying;  // found flying (daemon start, or a takeoff we missed)
        found_flying_ = true;
      }
      break;
    case FlightStatus::taking_off:
      break;  // the reply (or its timeout) decides
    case FlightStatus::flying:
      if (!air && grounded_count_ >= p_.grounded_samples) {  // landed by itself (auto-land)
        flight_ = FlightStatus::landed;
        found_flying_ = false;
      }
      break;
    case FlightStatus::landing:
      if (!air && grounded_count_ >= 2) {
        flight_ = FlightStatus::landed;
        found_flying_ = false;
        land_acked_ = false;
        if (out_.active && (out_.cmd == Command::land || out_.cmd == Command::emergency)) {
          const Outstanding o = out_;
          displace(now);  // its "ok" may still come: discard it then
          finish_action(o.seq, o.action, ActionResult::ok, {});
        }
      }
      break;
  }
}

void Link::update_liveness(std::int64_t now) noexcept {
  if (!ever_heard_) {
    link_ = LinkState::connecting;
    return;
  }
  if (now - last_rx_ >= p_.link_timeout_ns) {
    if (link_ != LinkState::lost) {  // silent: assume SDK mode gone (reboot) and re-handshake
      link_ = LinkState::lost;
      sdk_mode_ = false;
      handshake_failures_ = 0;
      next_handshake_ = now;
      if (land_held()) displace(now, false);  // no takeoff reply is coming: the land goes now
      if (out_.active && (out_.action == Action::land || out_.action == Action::emergency)) {
        const Outstanding o = out_;  // its reply may never come: queue it again behind `command`
        displace(now, false);
        if (!queued_.active) queued_ = Queued{true, o.action, o.seq, o.attempt};
        probe_due_ = true;
      }
    }
    return;
  }
  link_ = sdk_mode_ ? LinkState::ok : LinkState::connecting;
}

// ---- link quality -----------------------------------------------------------------------------

void Link::record_outcome(bool answered, std::int64_t rtt_ns, bool rtt_sample) noexcept {
  outcome_bits_ = (outcome_bits_ << 1) | (answered ? 0U : 1U);
  outcome_count_ = std::min(outcome_count_ + 1, LinkQuality::kLossWindow);
  if (!answered) {
    ++lost_;
    return;
  }
  ++answered_;
  if (!rtt_sample) return;
  const std::int64_t us = std::clamp<std::int64_t>(rtt_ns / 1000, 0, INT32_MAX);
  rtt_us_[rtt_head_] = static_cast<std::int32_t>(us);
  rtt_head_ = (rtt_head_ + 1) % LinkQuality::kRttSamples;
  rtt_count_ = std::min(rtt_count_ + 1, LinkQuality::kRttSamples);
}

LinkQuality Link::quality(std::int64_t now) const noexcept {
  LinkQuality q;
  std::size_t in_window = 0;
  for (std::size_t k = 0; k < state_count_; ++k) {
    const std::int64_t t = state_times_[k];
    if (t <= now && now - t < LinkQuality::kStateWindowNs) ++in_window;
  }
  q.state_hz = static_cast<double>(in_window) * 1e9 / LinkQuality::kStateWindowNs;
  q.window = outcome_count_;
  const std::uint32_t mask = outcome_count_ >= 32 ? 0xffffffffU : ((1U << outcome_count_) - 1U);
  const int lost_in_window = std::popcount(outcome_bits_ & mask);
  q.lost_pct = outcome_count_ == 0 ? 0.0 : 100.0 * lost_in_window / outcome_count_;
  q.lost = lost_;
  q.answered = answered_;
  q.rtt_samples = static_cast<std::uint32_t>(rtt_count_);
  if (rtt_count_ > 0) {
    std::int32_t sorted[LinkQuality::kRttSamples];
    std::copy_n(rtt_us_, rtt_count_, sorted);
    std::sort(sorted, sorted + rtt_count_);
    // Nearest rank: the smallest sample with at least p of the samples at or below it.
    const auto rank = [&](double p) {
      const auto r = static_cast<std::size_t>(std::ceil(p * static_cast<double>(rtt_count_)));
      return sorted[std::clamp<std::size_t>(r, 1, rtt_count_) - 1];
    };
    q.rtt_p50_ms = rank(0.50) / 1000.0;
    q.rtt_p99_ms = rank(0.99) / 1000.0;
  }
  q.garbage = counters_.garbage;
  return q;
}

}  // namespace skein::tello
