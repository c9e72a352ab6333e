// Tello SDK text encoding and parsing (see sdk.hpp). Everything here is control-loop safe.
#include "skein/tello/sdk.hpp"

#include "skein/core/enum_names.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>

namespace skein::tello {
namespace {

bool printable(unsigned char ch) noexcept {
  return ch >= 0x20 && ch < 0x7f;
}
bool space(char ch) noexcept {
  return ch == ' ' || ch == '\t' || ch == '\r' || ch == '\n';
}

std::string_view trim(std::string_view s) noexcept {
  while (!s.empty() && space(s.front())) s.remove_prefix(1);
  while (!s.empty() && space(s.back())) s.remove_suffix(1);
  return s;
}

bool iequal_prefix(std::string_view s, std::string_view prefix) noexcept {
  if (s.size() < prefix.size()) return false;
  for (std::size_t i = 0; i < prefix.size(); ++i) {
    char c = s[i];
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
    if (c != prefix[i]) return false;
  }
  return true;
}

/// A complete decimal number (the whole view), finite.
bool parse_number(std::string_view s, double& out) noexcept {
  if (s.empty()) return false;
  const char* first = s.data();
  const char* last = s.data() + s.size();
  if (*first == '+') ++first;  // from_chars rejects a leading '+'
  double v = 0.0;
  const auto r = std::from_chars(first, last, v);
  if (r.ec != std::errc() || r.ptr != last || !std::isfinite(v)) return false;
  out = v;
  return true;
}

/// A number that fits an int (rounded); rejects absurd magnitudes.
bool parse_int(std::string_view s, int& out) noexcept {
  if (!s.empty() && s.front() != '+') {  // the common case: a plain integer
    int i = 0;
    const auto r = std::from_chars(s.data(), s.data() + s.size(), i);
    if (r.ec == std::errc() && r.ptr == s.data() + s.size()) {
      out = i;
      return true;
    }
  }
  double v = 0.0;
  if (!parse_number(s, v) || std::fabs(v) > 1e9) return false;
  out = static_cast<int>(std::lround(v));
  return true;
}

bool iequal(std::string_view a, std::string_view lower) noexcept {
  return a.size() == lower.size() && iequal_prefix(a, lower);
}

/// The units read replies carry on some firmware (../shared/reference/tello-sdk.md, "Replies";
/// TelloSwift's DroneTello.swift: speed? "100.0", time? "11s", tof? "875mm", height? "15dm",
/// temp? "85~88C"). A known list, so a serial number such as "0TQZH77ED00H1A" is no number.
constexpr std::string_view kUnits[] = {"s", "mm", "cm", "dm", "m", "C", "%"};

/// A decimal number followed by nothing or one of kUnits.
bool parse_number_unit(std::string_view s, double& out, std::string_view& unit) noexcept {
  std::size_t n = s.size();
  while (n > 0 && ((s[n - 1] >= 'a' && s[n - 1] <= 'z') || (s[n - 1] >= 'A' && s[n - 1] <= 'Z') ||
                   s[n - 1] == '%'))
    --n;
  const std::string_view suffix = s.substr(n);
  if (!suffix.empty() &&
      std::find(std::begin(kUnits), std::end(kUnits), suffix) == std::end(kUnits))
    return false;
  if (!parse_number(s.substr(0, n), out)) return false;
  unit = suffix;
  return true;
}

ErrorKind classify_error(std::string_view s) noexcept {
  if (iequal_prefix(s, "out of range")) return ErrorKind::out_of_range;
  std::string_view rest = trim(s.substr(5));  // after "error"
  if (rest.empty()) return ErrorKind::bare;
  if (iequal(rest, "motor stop")) return ErrorKind::motor_stop;
  if (iequal(rest, "not joystick")) return ErrorKind::not_joystick;
  if (iequal(rest, "no valid imu")) return ErrorKind::no_valid_imu;
  if (iequal(rest, "auto land")) return ErrorKind::auto_land;
  if (iequal(rest, "run timeout")) return ErrorKind::run_timeout;
  return ErrorKind::other;
}

struct Appender {
  CommandText t;
  void put(std::string_view s) noexcept {
    const std::size_t n = std::min(s.size(), sizeof(t.data) - t.size);
    std::copy_n(s.data(), n, t.data + t.size);
    t.size += n;
  }
  void put(int v) noexcept {
    const auto r = std::to_chars(t.data + t.size, t.data + sizeof(t.data), v);
    if (r.ec == std::errc()) t.size = static_cast<std::size_t>(r.ptr - t.data);
  }
};

constexpr std::string_view kFieldNames[kStateFieldCount] = {
    "mid",   "x",     "y",   "z", "mpry", "pitch", "roll", "yaw", "vgx", "vgy", "vgz",
    "templ", "temph", "tof", "h", "bat",  "baro",  "time", "agx", "agy", "agz"};

/// Stores one value; false if it did not parse.
bool store_field(StateField f, std::string_view v, StateSample& s) noexcept {
  int* ints[kStateFieldCount] = {&s.mid, &s.x,   &s.y,    &s.z,    nullptr,  &s.pitch, &s.roll,
                                 &s.yaw, &s.vgx, &s.vgy,  &s.vgz,  &s.templ, &s.temph, &s.tof,
                                 &s.h,   &s.bat, nullptr, &s.time, nullptr,  nullptr,  nullptr};
  const auto i = static_cast<std::size_t>(f);
  switch (f) {
    case StateField::mpry: {  // "p,r,y"
      int vals[3];
      for (int k = 0; k < 3; ++k) {
        const std::size_t comma = k < 2 ? v.find(',') : v.size();
        if (comma == std::string_view::npos || !parse_int(v.substr(0, comma), vals[k]))
          return false;
        v.remove_prefix(k < 2 ? comma + 1 : comma);
      }
      std::copy_n(vals, 3, s.mpry);
      return true;
    }
    case StateField::baro:
      return parse_number(v, s.baro);
    case StateField::agx:
      return parse_number(v, s.agx);
    case StateField::agy:
      return parse_number(v, s.agy);
    case StateField::agz:
      return parse_number(v, s.agz);
    default:
      return i < kStateFieldCount && ints[i] != nullptr && parse_int(v, *ints[i]);
  }
}

}  // namespace

std::string_view command_text(Command c) noexcept {
  switch (c) {
    case Command::command:
      return "command";
    case Command::takeoff:
      return "takeoff";
    case Command::land:
      return "land";
    case Command::emergency:
      return "emergency";
    case Command::stop:
      return "stop";
    case Command::keepalive:
      return "keepalive";
    case Command::battery:
      return "battery?";
    case Command::sdk:
      return "sdk?";
    case Command::sn:
      return "sn?";
    case Command::time:
      return "time?";
    case Command::speed:
      return "speed?";
    case Command::wifi:
      return "wifi?";
  }
  return "command";
}

bool is_serial(std::string_view s) noexcept {
  if (s.empty() || s.size() > kMaxSerial) return false;
  for (const char ch : s)
    if (!((ch >= '0' && ch <= '9') || (ch >= 'A' && ch <= 'Z') || (ch >= 'a' && ch <= 'z')))
      return false;
  return true;
}

bool is_query(Command c) noexcept {
  const std::string_view t = command_text(c);
  return !t.empty() && t.back() == '?';
}

CommandText encode_rc(const core::Rc& rc) noexcept {
  Appender out;
  out.put("rc");
  for (int v : {rc.a, rc.b, rc.c, rc.d}) {
    out.put(" ");
    out.put(std::clamp(v, -100, 100));
  }
  return out.t;
}

CommandText encode_speed(int cm_per_s) noexcept {
  Appender out;
  out.put("speed ");
  out.put(std::clamp(cm_per_s, 10, 100));
  return out.t;
}

CommandText encode_move(Move m, int cm) noexcept {
  constexpr std::string_view names[] = {"up ", "down ", "left ", "right ", "forward ", "back "};
  Appender out;
  out.put(names[static_cast<std::size_t>(m) % 6]);
  out.put(std::clamp(cm, 20, 500));
  return out.t;
}

CommandText encode_turn(bool clockwise, int deg) noexcept {
  Appender out;
  out.put(clockwise ? "cw " : "ccw ");
  out.put(std::clamp(deg, 1, 360));
  return out.t;
}

Reply parse_reply(std::string_view bytes) noexcept {
  Reply r;
  const std::string_view s = trim(bytes);
  r.text = s;
  if (s.empty()) return r;  // garbage
  for (char ch : s)
    if (!printable(static_cast<unsigned char>(ch))) {
      r.text = {};
      return r;  // garbage: 0xCC, 0xFF, binary
    }
  if (iequal_prefix(s, "ok") && (s.size() == 2 || s[2] == ',' || s[2] == ' ')) {
    r.kind = ReplyKind::ok;
    r.text = trim(s.substr(std::min<std::size_t>(3, s.size())));
    return r;
  }
  if (iequal_prefix(s, "error") || iequal_prefix(s, "out of range")) {
    r.kind = ReplyKind::error;
    r.error = classify_error(s);
    return r;  // keep the whole message ("error Motor stop")
  }
  if (iequal_prefix(s, "unknown command")) {
    r.kind = ReplyKind::unknown_command;
    r.error = ErrorKind::unknown_command;
    std::string_view rest = s.substr(15);
    if (!rest.empty() && rest.front() == ':') rest.remove_prefix(1);
    r.text = trim(rest);
    return r;
  }
  r.kind = ReplyKind::value;
  r.has_number = parse_number_unit(s, r.number, r.unit);
  return r;
}

namespace {
constexpr core::EnumNames<ErrorKind, 10> kErrorKindNames{{
    {ErrorKind::none, "none"},
    {ErrorKind::bare, "error"},
    {ErrorKind::motor_stop, "motor_stop"},
    {ErrorKind::not_joystick, "not_joystick"},
    {ErrorKind::no_valid_imu, "no_valid_imu"},
    {ErrorKind::auto_land, "auto_land"},
    {ErrorKind::run_timeout, "run_timeout"},
    {ErrorKind::out_of_range, "out_of_range"},
    {ErrorKind::unknown_command, "unknown_command"},
    {ErrorKind::other, "other"},
}};
static_assert(core::covers(kErrorKindNames, ErrorKind::other) &&
              core::names_unique(kErrorKindNames));
}  // namespace

std::string_view error_kind_name(ErrorKind k) noexcept {
  return core::name_of(kErrorKindNames, k, "other");
}

bool length_cm(const Reply& r, double& cm) noexcept {
  if (r.kind != ReplyKind::value || !r.has_number) return false;
  double scale = 0.0;
  if (r.unit.empty() || r.unit == "cm")
    scale = 1.0;
  else if (r.unit == "mm")
    scale = 0.1;
  else if (r.unit == "dm")
    scale = 10.0;
  else if (r.unit == "m")
    scale = 100.0;
  else
    return false;
  cm = r.number * scale;
  return true;
}

bool parse_temperature(std::string_view text, int& lo, int& hi) noexcept {
  std::string_view s = trim(text);
  if (s.empty() || (s.back() != 'C' && s.back() != 'c')) return false;
  s.remove_suffix(1);
  const std::size_t tilde = s.find('~');
  int a = 0, b = 0;
  if (!parse_int(trim(s.substr(0, tilde)), a)) return false;
  if (tilde == std::string_view::npos)
    b = a;
  else if (!parse_int(trim(s.substr(tilde + 1)), b))
    return false;
  if (a > b) return false;
  lo = a;
  hi = b;
  return true;
}

std::string_view reply_kind_name(ReplyKind k) noexcept {
  switch (k) {
    case ReplyKind::ok:
      return "ok";
    case ReplyKind::error:
      return "error";
    case ReplyKind::value:
      return "value";
    case ReplyKind::unknown_command:
      return "unknown_command";
    case ReplyKind::garbage:
      return "garbage";
  }
  return "garbage";
}

bool parse_state(std::string_view bytes, StateSample& out) noexcept {
  out = StateSample{};
  std::string_view rest = bytes;
  while (!rest.empty()) {
    const std::size_t semi = rest.find(';');
    std::string_view tok = trim(rest.substr(0, semi));
    rest = semi == std::string_view::npos ? std::string_view{} : rest.substr(semi + 1);
    if (tok.empty()) continue;
    const std::size_t colon = tok.find(':');
    bool clean = true;
    for (char ch : tok) clean = clean && printable(static_cast<unsigned char>(ch));
    if (!clean || colon == std::string_view::npos || colon == 0) {
      ++out.bad_fields;
      continue;
    }
    const std::string_view key = tok.substr(0, colon);
    const std::string_view val = trim(tok.substr(colon + 1));
    std::size_t idx = kStateFieldCount;
    for (std::size_t i = 0; i < kStateFieldCount; ++i)
      if (kFieldNames[i] == key) {
        idx = i;
        break;
      }
    if (idx == kStateFieldCount) {
      ++out.unknown_keys;
      continue;
    }
    const auto f = static_cast<StateField>(idx);
    if (store_field(f, val, out))
      out.present |= 1U << idx;
    else
      ++out.bad_fields;
  }
  return out.present != 0;
}

std::string_view state_field_name(StateField f) noexcept {
  const auto i = static_cast<std::size_t>(f);
  return i < kStateFieldCount ? kFieldNames[i] : std::string_view{"?"};
}

}  // namespace skein::tello
