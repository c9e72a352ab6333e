// Shared by the config tests: a valid base config, text edits that break one rule, and the
// 1-based position of the token an error must point at (computed from the text, not typed in).
#pragma once

#include <catch2/catch.hpp>
#include <string>
#include <utility>
#include <vector>

#include "skein/config/loader.hpp"

namespace skein::config::test {

// A complete, valid config (loopback addresses only; nothing here sends traffic anywhere).
inline const std::string kBase = R"(drones:
  - {name: uav1, ip: 127.0.0.11, body_id: 1}
  - {name: uav2, ip: 127.0.0.12, body_id: 2}
  - {name: uav3, ip: 127.0.0.13, body_id: 3}
leader: uav1
mocap:
  protocol: natnet
  server_ip: 127.0.0.2
  rate_hz: 120
  up_axis: z
tello:
  local_ip: 127.0.0.1
  command_local_port: 9889
  state_port: 8890
loop:
  rate_hz: 50
control:
  xy: {kp: 60, ki: 8, kd: 30, u_max: 60, nu: 0.7, e_max: 0.3, anti_windup: multi_type}
  z: {kp: 80, ki: 10, d_cutoff_hz: 5}
  yaw: {kp: 70}
formations:
  triangle:
    slots:
      uav2: [-0.8, 0.8]
      uav3: [-0.8, -0.8]
  column:
    slots:
      uav2: [-0.9, 0.0]
      uav3: {lx: -1.8, ly: 0.0, dz: 0.2, dyaw_deg: 90}
  wide:
    generate: {shape: v, spacing: 0.9}
trajectories:
  hover: {kind: hover, center: [0, 0, 1.0]}
  circle: {kind: circle, center: [0, 0, 1.0], radius: 1.0, speed: 0.5}
  square: {kind: waypoints, speed: 0.4, waypoints: [[1, 1, 1], [1, -1, 1], [-1, -1, 1]]}
default_formation: column
default_trajectory: circle
safety:
  min_separation_m: 0.5
  geofence_min: [-3, -3, 0]
  geofence_max: [3, 3, 2.5]
control_socket:
  path: /tmp/skein-config-test.sock
  group: ""
flight_log:
  enabled: false
  directory: /tmp/skein-config-test-flights
)";

/// `text` with the single occurrence of `from` replaced by `to` (fails the test if `from` is not
/// there exactly once).
inline std::string edit(const std::string& text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  REQUIRE(at != std::string::npos);
  REQUIRE(text.find(from, at + 1) == std::string::npos);
  std::string out = text;
  out.replace(at, from.size(), to);
  return out;
}

struct Position {
  int line = 0;
  int column = 0;
};

/// 1-based line/column of `target` inside the single occurrence of `context` in `text` (the last
/// occurrence of target within context).
inline Position position_of(const std::string& text, const std::string& context,
                            const std::string& target) {
  const auto at = text.find(context);
  REQUIRE(at != std::string::npos);
  REQUIRE(text.find(context, at + 1) == std::string::npos);
  const auto in = context.rfind(target);
  REQUIRE(in != std::string::npos);
  const std::size_t offset = at + in;
  Position p{1, 1};
  for (std::size_t i = 0; i < offset; ++i) {
    if (text[i] == '\n') {
      ++p.line;
      p.column = 1;
    } else {
      ++p.column;
    }
  }
  return p;
}

/// The errors with this path.
inline std::vector<ConfigError> errors_at(const LoadResult& r, const std::string& path) {
  std::vector<ConfigError> out;
  for (const auto& e : r.errors)
    if (e.path == path) out.push_back(e);
  return out;
}

/// One broken rule: an edit of kBase, the error's path, where it must point (target inside
/// context, in the edited text) and words its message must contain.
struct Rule {
  const char* what;
  std::string from, to;
  std::string path;
  std::string context, target;
  std::string message;
};

/// Applies the rule to `base` (default kBase), loads, and checks that an error with the path,
/// position and message exists.
inline void check_rule(const Rule& rule, const std::string& base = kBase) {
  INFO("rule: " << rule.what);
  const std::string text = edit(base, rule.from, rule.to);
  const LoadResult r = load_config_string(text, "rule.yaml");
  INFO(format_errors(r.errors));
  REQUIRE_FALSE(r.ok());
  const Position want = position_of(text, rule.context, rule.target);
  bool found = false;
  for (const auto& e : errors_at(r, rule.path)) {
    if (e.line == want.line && e.column == want.column &&
        e.message.find(rule.message) != std::string::npos) {
      found = true;
      CHECK(e.file == "rule.yaml");
    }
  }
  INFO("want " << rule.path << " at " << want.line << ":" << want.column << " with '"
               << rule.message << "'");
  CHECK(found);
}

}  // namespace skein::config::test
