// One simulated Tello's SDK behaviour: command handling, replies and the state string. Pure: no
// sockets or clocks (`now` is injected); it drives its body in a World. Never run in a control loop
// (handle() and state_string() allocate their reply strings).
//
// Behaviour (what the lab shows a client; see README "skein-sim"):
// - Before `command` the drone is not in SDK mode: every other command is ignored (no reply), like
// a
//   real Tello. `command` replies `ok` and the lab starts the ~10 Hz state stream.
// - `takeoff`, `land` and moves reply `ok` when done (deferred: update() hands the reply back).
//   While one executes, every command except `rc`, `stop` (moves only) and `emergency` gets
//   `error`.
// - `rc a b c d`: latched, no reply; malformed -> `error`, a value outside -100..100 -> `out of
// range`.
// - Reads: `battery?` `sdk?` `sn?` `speed?` `time?` `wifi?` reply bare integers (sn: the serial).
// - Moves: distance 20..500 cm, cw/ccw 1..360 deg, `go x y z s` with |x|,|y|,|z| <= 500, s 10..100
//   and not all of |x|,|y|,|z| <= 20; `speed x` 10..100. Outside -> `out of range`; non-numbers or
//   a wrong argument count -> `error`; a move or takeoff while landed at the battery floor or a
//   move while landed -> `error Motor stop`; takeoff while airborne -> `error`; land while landed
//   -> `ok`.
// - Unknown commands -> `unknown command: X` (X the command as received, printable part).
// - No command for `auto_land_s` while hovering/flying on rc (counted from the last command or the
//   end of the last takeoff/move) -> the drone lands by itself. Battery drains while the motors
//   run; at the floor it lands and from then on takeoff/moves answer `error Motor stop`.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

#include "skein/sim/world.hpp"

namespace skein::sim {

struct TelloParams {
  double auto_land_s = 15.0;  // land after this long without any command
  double battery_start_pct = 100.0;
  double battery_drain_pct_per_s = 0.13;  // while motors run (~12 min from full to the floor)
  double battery_floor_pct = 10.0;        // at or below: lands, motors refuse to start
  std::string serial = "0TQZKSIM000001";
  int sdk_version = 30;        // `sdk?` reply
  int wifi_snr = 90;           // `wifi?` reply
  double baro_base_m = 100.0;  // baro at ground level (m); relative use only
};

class TelloDrone {
 public:
  /// The drone drives body `index` of `world` (which must outlive it).
  TelloDrone(World& world, std::size_t index, TelloParams params);

  /// Handles one command datagram received at `now`. Returns the immediate reply, or nothing
  /// (rc, ignored, silent, or deferred until the action completes: see update()).
  std::optional<std::string> handle(std::string_view cmd, double now);

  /// Call after each World::step(dt, now): battery drain, auto-land, and completion of takeoff,
  /// land and moves. Returns a deferred reply (e.g. `ok` for a finished takeoff) once.
  std::optional<std::string> update(double now, double dt);

  /// The SDK 2.0/3.0 state datagram, all fields in order, `\r\n`-terminated (units: see README).
  std::string state_string(double now) const;

  bool sdk_mode() const noexcept { return sdk_mode_; }
  /// True while rebooting: no replies, no state.
  bool silent(double now) const noexcept { return now < silent_until_; }
  double battery_pct() const noexcept { return battery_; }
  /// Sets the battery (fault injection); at or below the floor the drone lands on the next update.
  void set_battery(double pct) noexcept;
  /// Reboot: motors stop (an airborne drone falls), silent for `silent_s`, then back out of SDK
  /// mode.
  void reboot(double now, double silent_s) noexcept;
  std::size_t index() const noexcept { return index_; }
  const TelloParams& params() const noexcept { return params_; }
  TelloParams& params() noexcept { return params_; }

 private:
  enum class Pending { none, takeoff, land, move };
  std::optional<std::string> execute(std::string_view cmd, double now);
  std::optional<std::string> start_move(std::string_view verb, std::string_view args);

  World& world_;
  std::size_t index_;
  TelloParams params_;
  bool sdk_mode_ = false;
  Pending pending_ = Pending::none;
  double last_command_ = 0.0;
  double battery_;
  bool battery_dead_ = false;
  bool auto_landing_ = false;
  double silent_until_ = -1.0;
  int speed_cm_s_ = 100;  // `speed x` setting, used by the move commands
};

}  // namespace skein::sim
