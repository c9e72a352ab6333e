// The Tello UDP SDK as text: command encoding, reply classification and the state-string parser
// (facts: ../shared/reference/tello-sdk.md). Pure: no sockets, clocks, threads or allocation.
// Every function here is control-loop safe (no allocation, lock, log or block); the views they
// return point into the caller's buffers.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "skein/core/rc.hpp"

namespace skein::tello {

// ---- commands ---------------------------------------------------------------------------------

/// The commands Skein sends that take no argument.
enum class Command : std::uint8_t {
  command,  // enter SDK mode (starts the state stream)
  takeoff,
  land,
  emergency,  // motors stop at once
  stop,       // hover (interrupts a move)
  keepalive,  // SDK 3.0 only
  battery,    // "battery?" -> percent
  sdk,        // "sdk?"
  sn,         // "sn?"
  time,       // "time?" -> motor seconds
  speed,      // "speed?"
  wifi,       // "wifi?"
};

/// The datagram text of `c` (e.g. "battery?"). Control-loop safe.
std::string_view command_text(Command c) noexcept;

/// True for read commands ("...?"), whose reply is a bare value rather than ok/error.
bool is_query(Command c) noexcept;

/// A command with arguments, encoded into a fixed buffer (no allocation).
struct CommandText {
  char data[48] = {};
  std::size_t size = 0;
  std::string_view view() const noexcept { return {data, size}; }
};

/// "rc a b c d", each value clamped to -100..100 (a right+, b forward+, c up+, d clockwise+).
CommandText encode_rc(const core::Rc& rc) noexcept;
/// "speed x", x clamped to the SDK's 10..100 cm/s.
CommandText encode_speed(int cm_per_s) noexcept;

enum class Move : std::uint8_t { up, down, left, right, forward, back };
/// "up x" ... "back x", x clamped to 20..500 cm. Never retry these blindly (relative moves).
CommandText encode_move(Move m, int cm) noexcept;
/// "cw x" (clockwise) or "ccw x", x clamped to 1..360 degrees.
CommandText encode_turn(bool clockwise, int deg) noexcept;

// ---- replies ----------------------------------------------------------------------------------

enum class ReplyKind : std::uint8_t {
  ok,               // "ok" (any case), also "OK,drone will reboot in 3s" (text = the remainder)
  error,            // "error", "error Motor stop", "out of range" (text = the message)
  value,            // a bare value ("87", "20", "0TQZH77ED00H1A"); number set when numeric
  unknown_command,  // "unknown command: X" (text = X)
  garbage,          // empty, a lone 0xCC/0xFF byte, or any non-printable content
};

/// What an error reply says (../shared/reference/tello-sdk.md, "Errors seen in the wild"; matched
/// case-insensitively: the reference writes `error Auto Land`, field reports `error Auto land`).
enum class ErrorKind : std::uint8_t {
  none,             // not an error reply
  bare,             // "error" alone
  motor_stop,       // "error Motor stop" (usually a low battery)
  not_joystick,     // "error Not joystick"
  no_valid_imu,     // "error No valid imu"
  auto_land,        // "error Auto land": the drone is landing by itself
  run_timeout,      // "error Run timeout"
  out_of_range,     // "out of range"
  unknown_command,  // "unknown command: X"
  other,            // any other "error ..." text
};

struct Reply {
  ReplyKind kind = ReplyKind::garbage;
  std::string_view text;  // trimmed; points into the parsed bytes
  // Value replies: `text` is a decimal number, optionally followed by a unit the firmware writes
  // (`unit`: one of s, mm, cm, dm, m, C, %; e.g. "11s", "100mm", "10dm"). A range such as
  // temp?'s "63~65C" is no single number: use parse_temperature().
  bool has_number = false;
  double number = 0.0;
  std::string_view unit;
  ErrorKind error = ErrorKind::none;
};

/// Classifies one reply datagram; strips surrounding whitespace and "\r\n". Control-loop safe.
Reply parse_reply(std::string_view bytes) noexcept;

std::string_view reply_kind_name(ReplyKind k) noexcept;

/// The longest serial number Skein accepts (a Tello's `sn?` answers 14 characters).
inline constexpr std::size_t kMaxSerial = 32;
/// A serial number as `sn?` answers it and drones[].serial names it: 1..kMaxSerial ASCII letters
/// and digits. Control-loop safe.
bool is_serial(std::string_view s) noexcept;
std::string_view error_kind_name(ErrorKind k) noexcept;

/// A length value reply in cm: tof? answers "100mm", height? "10dm" (TelloSwift's DroneTello.swift
/// records "875mm" and "15dm" from real drones, though the SDK guide says cm); a bare number is
/// taken as cm. False when `r` is no number or its unit is no length. Control-loop safe.
bool length_cm(const Reply& r, double& cm) noexcept;

/// temp?'s "63~65C" (low~high, degrees C; TelloSwift records "85~88C"); a single "63C" gives
/// lo == hi. False for anything else. Control-loop safe.
bool parse_temperature(std::string_view text, int& lo, int& hi) noexcept;

// attitude? ("pitch:0;roll:0;yaw:0;") and acceleration? ("agx:-5.00;agy:7.00;agz:-999.00;") reply
// with key:value pairs of the state string's keys: parse_state() reads them (Skein sends neither).

// ---- state telemetry --------------------------------------------------------------------------

/// The state-string keys Skein knows. Bit i of StateSample::present is field i.
enum class StateField : std::uint8_t {
  mid,
  x,
  y,
  z,
  mpry,  // mission-pad fields (SDK 2.0+ only)
  pitch,
  roll,
  yaw,  // degrees
  vgx,
  vgy,
  vgz,  // undocumented units (cm/s or dm/s depending on the driver)
  templ,
  temph,  // degrees C
  tof,
  h,     // cm
  bat,   // percent
  baro,  // relative only (units disputed)
  time,  // seconds the motors have run
  agx,
  agy,
  agz,  // 0.001 g (agz ~ -1000 at rest)
  count_
};
inline constexpr std::size_t kStateFieldCount = static_cast<std::size_t>(StateField::count_);

/// One parsed state datagram. Integer fields (all but baro and ag*) are rounded; absent fields
/// keep 0 and their `present` bit clear.
struct StateSample {
  std::uint32_t present = 0;       // bit per StateField
  std::uint16_t unknown_keys = 0;  // well-formed key:value pairs with a key Skein does not know
  std::uint16_t bad_fields = 0;    // tokens that were not key:value or whose value did not parse
  int mid = 0, x = 0, y = 0, z = 0;
  int mpry[3] = {0, 0, 0};
  int pitch = 0, roll = 0, yaw = 0;
  int vgx = 0, vgy = 0, vgz = 0;
  int templ = 0, temph = 0;
  int tof = 0, h = 0;
  int bat = 0;
  double baro = 0.0;
  int time = 0;
  double agx = 0.0, agy = 0.0, agz = 0.0;

  bool has(StateField f) const noexcept { return (present >> static_cast<unsigned>(f)) & 1U; }
};

/// Parses a state datagram by key (never by position); tolerates SDK 1.3 strings (no mid..mpry),
/// unknown and missing keys, garbage tokens, truncation and a missing "\r\n". Returns false when
/// not a single known field parsed (garbage; `out` is then all-absent). Control-loop safe.
bool parse_state(std::string_view bytes, StateSample& out) noexcept;

std::string_view state_field_name(StateField f) noexcept;

}  // namespace skein::tello
