// One simulated Tello's SDK behaviour: command handling, replies and the state string. Pure: no
// sockets or clocks (`now` is injected); it drives its body in a World. Never run in a control loop
// (handle() and state_string() allocate their reply strings).
//
// Behaviour (what the lab shows a client; see README "skein-sim"):
// - Before `command` the drone is not in SDK mode: every other command is ignored (no reply),
//   like a real Tello. `command` replies `ok` and the lab starts the ~10 Hz state stream.
// - `takeoff`, `land` and moves reply `ok` when done (deferred: update() hands the reply back).
//   While one executes, every command except `rc`, `stop` (moves only) and `emergency` gets
//   `error`.
// - `rc a b c d`: latched, no reply; malformed -> `error`, a value outside -100..100 ->
//   `out of range`.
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
//
// Firmware::realistic (the default) adds what real Tello EDU firmware does (tello_firmware.cpp;
// every fact with its source there): no reply to `emergency`; every read an EDU answers, in its
// format and units (`speed?` -> `100.0`, `time?` -> `11s`, `height?` -> `10dm`, ...); the SDK 3.0
// commands (`motoron`, `reboot`, `port`, video/mission-pad settings, `flip`, `curve`, ...);
// takeoff `ok` 5-7 s after the command; reply latency with jitter (reply_delay_s()); non-rc
// commands closer than ~0.1 s dropped under a knob; moves ending a few cm off target; dirty
// replies (garbage bytes, error replies) under knobs; a noisy state string with quantised h/tof.
// All randomness comes from a generator seeded with TelloParams::seed and the drone's index.
// Scripted reply faults (script_reply) apply in both modes. Firmware::ideal is the old behaviour.
//
// Models (TelloParams::model, either firmware):
// - TelloModel::edu (the default): SDK 2.0/3.0. `ap <ssid> <password>` answers
//   `OK,drone will reboot in 3s` (tello-sdk.md), `ap_reboot_s` later the drone reboots (silent for
//   reboot_silent_s) and comes back in station mode: access_point() turns false and the lab moves
//   its socket to the station address. A wrong argument count -> `error`.
// - TelloModel::plain: a plain Tello on SDK 1.3. What SDK 2.0/3.0 added is unknown to it
//   (`unknown command: X`): `sdk?`, `sn?`, `stop`, `keepalive`, the SDK 3.0 commands and reads
//   (`motoron`, `reboot`, `port`, `setfps`, ..., `active?`) and the mission-pad ones (`mon`,
//   `moff`, `mdirection`, `jump`); `ap` gets no reply at all and does nothing; the state string has
//   no mission-pad fields (mid..mpry). `sn?` is an SDK 2.0 read (the SDK 1.3 guide lists no
//   serial read), hence unknown: a plain Tello cannot be named by serial.
// - Access-point mode (TelloParams::access_point): the drone starts on its own network; it speaks
//   the SDK there as in station mode (`command` first). The lab binds its socket at the
//   access-point address until `ap` moves it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include "skein/sim/world.hpp"

namespace skein::sim {

enum class Firmware { ideal, realistic };
enum class TelloModel { edu, plain };

/// Probabilities (each in [0, 1], per reply or command) of dirty replies (realistic only).
struct FirmwareFaults {
  double garbage = 0.01;      // a reply replaced by one garbage byte (0xCC or 0xFF)
  double error = 0.0;         // a control/set command refused with a bare `error`
  double motor_stop = 0.0;    // ... with `error Motor stop`
  double not_joystick = 0.0;  // ... with `error Not joystick`
  double no_valid_imu = 0.0;  // ... with `error No valid imu`
  double auto_land = 0.0;     // ... with `error Auto land`
};

struct TelloParams {
  Firmware firmware = Firmware::realistic;
  std::uint32_t seed = 1;          // with the drone's index: the firmware's random generator
  double takeoff_min_s = 5.0;      // realistic: takeoff `ok` this long after the command ...
  double takeoff_max_s = 7.0;      // ... up to this (uniform)
  double reply_latency_s = 0.045;  // realistic: command -> reply delay, mean
  double reply_jitter_s = 0.005;   // ... +- this (uniform)
  double rapid_window_s = 0.1;     // a non-rc command this soon after the previous one ...
  double rapid_drop_p = 0.5;       // ... is dropped with this probability
  double move_error_m = 0.03;      // a move ends off its target by up to this per axis
  double reboot_silent_s = 3.0;    // the `reboot` command keeps the drone silent this long
  double ap_reboot_s = 3.0;        // `ap`: the reboot starts this long after the reply ("in 3s")
  FirmwareFaults faults;
  double auto_land_s = 15.0;  // land after this long without any command
  double battery_start_pct = 100.0;
  double battery_drain_pct_per_s = 0.13;  // while motors run (~12 min from full to the floor)
  double battery_floor_pct = 10.0;        // at or below: lands, motors refuse to start
  std::string serial = "0TQZKSIM000001";
  TelloModel model = TelloModel::edu;
  bool access_point = false;   // starts in access-point mode (its own network)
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
  /// Realistic: sensor noise (draws from the generator, hence not const).
  std::string state_string(double now);

  /// The delay before the reply just produced goes on the wire (0 in ideal). Draws once per call.
  double reply_delay_s();
  /// The next `count` replies (immediate or deferred) are replaced by `text` ("garbage": one
  /// garbage byte). Any mode.
  void script_reply(std::string text, int count);
  /// The state port set by `port <state> <video>` (0: not set, the lab's default).
  int state_port() const noexcept { return state_port_; }
  bool realistic() const noexcept { return params_.firmware == Firmware::realistic; }

  bool sdk_mode() const noexcept { return sdk_mode_; }
  /// True while rebooting: no replies, no state.
  bool silent(double now) const noexcept { return now < silent_until_; }
  double battery_pct() const noexcept { return battery_; }
  /// Sets the battery (fault injection); at or below the floor the drone lands on the next update.
  void set_battery(double pct) noexcept;
  /// Reboot: motors stop (an airborne drone falls), silent for `silent_s`, then back out of SDK
  /// mode.
  void reboot(double now, double silent_s) noexcept;
  /// How many reboots so far (the `reboot` fault or command, `ap`): the lab rebinds on a change.
  int reboots() const noexcept { return reboots_; }
  /// True while on its own access point (TelloParams::access_point, until `ap` reboots it).
  bool access_point() const noexcept { return access_point_; }
  bool plain() const noexcept { return params_.model == TelloModel::plain; }
  std::size_t index() const noexcept { return index_; }
  const TelloParams& params() const noexcept { return params_; }
  TelloParams& params() noexcept { return params_; }

 private:
  enum class Pending { none, takeoff, land, move };
  std::optional<std::string> execute(std::string_view cmd, double now);
  static bool sdk13(std::string_view verb);  // a command a plain Tello (SDK 1.3) knows
  std::optional<std::string> start_move(std::string_view verb, std::string_view args);
  bool start_world_move(const core::Vec3& delta, double turn_cw, double speed);
  // Realistic firmware (tello_firmware.cpp).
  std::optional<std::optional<std::string>> firmware_command(
      const std::vector<std::string_view>& tok, double now);
  std::optional<std::string> read(std::string_view verb);
  std::optional<std::string> refused();
  std::optional<std::string> dirty(std::optional<std::string> reply);
  bool chance(double p);
  int height_dm() const;
  int tof_cm() const;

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
  std::mt19937 rng_;
  double takeoff_due_ = 0.0;                  // realistic: takeoff `ok` not before this
  double last_non_rc_ = -1e9;                 // when the last non-rc command arrived
  bool motors_idle_ = false;                  // `motoron`: props at idle on the ground
  int state_port_ = 0;                        // `port <state> <video>`
  core::Vec3 acc_bias_ = core::Vec3::Zero();  // realistic IMU bias (mg)
  std::deque<std::string> scripted_;          // script_reply()
  int reboots_ = 0;
  bool access_point_ = false;
  double ap_reboot_at_ = -1.0;  // `ap` answered: reboot into station mode at this time (< 0: no)
};

}  // namespace skein::sim
