// Text helpers of the simulated Tello's command parser (tello_drone.cpp, tello_firmware.cpp).
// Internal to src/sim. Not for a control loop (split allocates).
#pragma once

#include <charconv>
#include <cmath>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace skein::sim {

namespace tello_text {

inline constexpr double kPi = 3.14159265358979323846;

inline std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r' ||
                        s.front() == '\n' || s.front() == '\0'))
    s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r' ||
                        s.back() == '\n' || s.back() == '\0'))
    s.remove_suffix(1);
  return s;
}

inline std::vector<std::string_view> split(std::string_view s) {
  std::vector<std::string_view> out;
  while (!s.empty()) {
    const auto b = s.find_first_not_of(' ');
    if (b == std::string_view::npos) break;
    s.remove_prefix(b);
    const auto e = s.find(' ');
    out.push_back(s.substr(0, e));
    if (e == std::string_view::npos) break;
    s.remove_prefix(e);
  }
  return out;
}

/// A whole-token decimal integer, or nothing.
inline std::optional<int> to_int(std::string_view t) {
  int v = 0;
  const char* end = t.data() + t.size();
  auto [p, ec] = std::from_chars(t.data(), end, v);
  if (ec != std::errc() || p != end) return std::nullopt;
  return v;
}

/// The printable part of a datagram, at most 64 characters (for `unknown command: X`).
inline std::string printable(std::string_view s) {
  std::string out;
  for (char c : s) {
    if (out.size() >= 64) break;
    if (c >= 0x20 && c < 0x7f) out.push_back(c);
  }
  return out;
}

inline int iround(double v) {
  return static_cast<int>(std::lround(v));
}

}  // namespace tello_text

}  // namespace skein::sim
