// Loading and validating a Skein config (config/skein.yaml, config/sim.yaml): every value is
// type- and range-checked, references between sections are resolved, and ALL errors are reported
// at once, each with the file, 1-based line and column of the offending YAML node, a path such as
// "drones[1].ip" and a message naming the rule that was broken.
//
// Also exports `Reader`, the one implementation of "read a typed value with a position-carrying
// error", so that other parts (skein-sim's `sim:` section) validate their YAML the same way.
//
// Not control-loop safe: everything here allocates and parses. Call it before the loop starts or
// from the reload path outside the loop, never from the loop.
#pragma once

#include <yaml-cpp/yaml.h>

#include <initializer_list>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "skein/config/config.hpp"
#include "skein/core/enum_names.hpp"
#include "skein/core/geometry.hpp"
#include "skein/core/limits.hpp"

namespace skein::config {

/// One broken rule. line/column are 1-based (from YAML::Mark); 0 when there is no position
/// (e.g. a file that cannot be opened). path is like "drones[1].ip" ("" for the whole file).
struct ConfigError {
  std::string file;
  int line = 0;
  int column = 0;
  std::string path;
  std::string message;
};

struct LoadResult {
  std::optional<Config> config;  // set if and only if errors is empty
  std::vector<ConfigError> errors;
  bool ok() const noexcept { return config.has_value(); }
};

/// Reads and validates a config file. Never throws (a missing/unreadable file is an error).
LoadResult load_config_file(const std::string& path);
/// Validates YAML text; `name` is used as the file name in errors and as Config::source_file.
LoadResult load_config_string(const std::string& yaml, const std::string& name = "<string>");

/// "file:line:col: path: message\n" per error ("file: path: message" without a position;
/// the "path: " part is left out when the path is empty).
std::string format_errors(const std::vector<ConfigError>& errors);

/// The slots of a formation for `followers` followers: a generated shape (`generate:`) through
/// core's make_v / make_column / make_line_abreast / make_circle / make_triangle, or the listed
/// slots as they are. The one place a shape becomes slots. Not control-loop safe (allocates).
core::Formation generate_formation(const FormationSpec& f, int followers);

/// The largest config file (bytes) the loader accepts; the counts are core/limits.hpp's.
inline constexpr std::size_t kMaxFileBytes = 1 << 20;
using core::kMaxDrones;
using core::kMaxFormations;
using core::kMaxTrajectories;
using core::kMaxWaypoints;

/// A numeric interval with open or closed ends, for range checks. describe() gives the rule as
/// text: "> 0", "in (0, 1)", "in [1, 65535]", ">= 0".
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;
  bool hi_open = false;

  static Range any() { return {}; }
  static Range positive() { return {0.0, std::numeric_limits<double>::infinity(), true, false}; }
  static Range non_negative() {
    return {0.0, std::numeric_limits<double>::infinity(), false, false};
  }
  static Range at_least(double lo) {
    return {lo, std::numeric_limits<double>::infinity(), false, false};
  }
  static Range closed(double lo, double hi) { return {lo, hi, false, false}; }
  static Range open(double lo, double hi) { return {lo, hi, true, true}; }
  static Range open_closed(double lo, double hi) { return {lo, hi, true, false}; }
  static Range port() { return closed(1, 65535); }

  bool contains(double v) const noexcept;
  std::string describe() const;
};

/// "a.b" / "a[3]": building error paths.
std::string join_path(const std::string& parent, std::string_view key);
std::string index_path(const std::string& parent, std::size_t i);
/// A number as the messages print it (%g, 6 significant digits).
std::string format_number(double v);
/// Whether `s` is a dotted-quad IPv4 address (inet_pton).
bool is_ipv4(const std::string& s) noexcept;

/// Reads typed values out of YAML nodes and collects ConfigErrors carrying the node's position.
///
/// Conventions for every get_*(map, path, key, out, ...):
///  - `map` is the parent map node, `path` its path, `key` the child's key;
///  - absent key: `out` keeps its value (the default) and the call returns false, unless
///    `required` is set, in which case "required key is missing" is reported at the map;
///  - present and valid: stored in `out`, returns true;
///  - present and invalid (wrong type, out of range, ...): reported at the value, `out` keeps its
///    value, returns false.
/// Use check_map() first on every map to report unknown keys (with "did you mean ...").
class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  const std::string& file() const noexcept { return file_; }
  const std::vector<ConfigError>& errors() const noexcept { return errors_; }
  std::vector<ConfigError> take_errors() { return std::move(errors_); }
  bool ok() const noexcept { return errors_.empty(); }

  /// Reports an error at a node (its position if it has one, else no position).
  void error(const YAML::Node& at, const std::string& path, std::string message);
  void error(const YAML::Mark& at, const std::string& path, std::string message);
  /// Appends errors from elsewhere (e.g. another Reader).
  void append(std::vector<ConfigError> more);

  /// Checks that `node` is a map (reports "expected a map ..." otherwise and returns false) and
  /// that all its keys are scalars, appear in `allowed` and appear once. An absent or null node
  /// counts as an empty map (returns true) unless `required`.
  bool check_map(const YAML::Node& node, const std::string& path,
                 std::span<const std::string_view> allowed, bool required = false);
  bool check_map(const YAML::Node& node, const std::string& path,
                 std::initializer_list<std::string_view> allowed, bool required = false) {
    return check_map(node, path, std::span<const std::string_view>(allowed.begin(), allowed.size()),
                     required);
  }
  /// Checks that `node` is a sequence of at most `max_items` items (absent: true unless required).
  bool check_sequence(const YAML::Node& node, const std::string& path, std::size_t max_items,
                      bool required = false);
  /// The child node, which may be invalid/undefined when absent (never throws).
  static YAML::Node child(const YAML::Node& map, std::string_view key);
  /// The key node itself (for errors about the key), invalid/undefined when absent.
  static YAML::Node key_node(const YAML::Node& map, std::string_view key);
  /// Whether the map has the key (with a non-null value).
  static bool has(const YAML::Node& map, std::string_view key);

  bool get_double(const YAML::Node& map, const std::string& path, std::string_view key, double& out,
                  Range range = Range::any(), bool required = false);
  bool get_int(const YAML::Node& map, const std::string& path, std::string_view key, int& out,
               Range range = Range::any(), bool required = false);
  bool get_port(const YAML::Node& map, const std::string& path, std::string_view key, int& out,
                bool required = false) {
    return get_int(map, path, key, out, Range::port(), required);
  }
  bool get_bool(const YAML::Node& map, const std::string& path, std::string_view key, bool& out,
                bool required = false);
  /// Any scalar as text; `non_empty` rejects "".
  bool get_string(const YAML::Node& map, const std::string& path, std::string_view key,
                  std::string& out, bool required = false, bool non_empty = true);
  bool get_ipv4(const YAML::Node& map, const std::string& path, std::string_view key,
                std::string& out, bool required = false);
  /// An angle written in degrees (range in degrees), stored in radians.
  bool get_degrees(const YAML::Node& map, const std::string& path, std::string_view key,
                   double& out_rad, Range range_deg = Range::any(), bool required = false);
  /// [x, y, z], each component in `range`.
  bool get_vec3(const YAML::Node& map, const std::string& path, std::string_view key,
                core::Vec3& out, Range range = Range::any(), bool required = false);
  /// One of the given names.
  template <typename E>
  bool get_enum(const YAML::Node& map, const std::string& path, std::string_view key, E& out,
                std::initializer_list<std::pair<std::string_view, E>> names,
                bool required = false) {
    std::string text;
    YAML::Node n = child(map, key);
    if (!get_string(map, path, key, text, required, false)) return false;
    for (const auto& [name, value] : names)
      if (text == name) {
        out = value;
        return true;
      }
    std::string list;
    for (const auto& nv : names) list += (list.empty() ? "" : "|") + std::string(nv.first);
    error(n, join_path(path, key), "must be one of " + list + " (got '" + text + "')");
    return false;
  }

  /// One of the names of an enum's name table (core/enum_names.hpp), listed in its order.
  template <typename E, std::size_t N>
  bool get_enum(const YAML::Node& map, const std::string& path, std::string_view key, E& out,
                const core::EnumNames<E, N>& names, bool required = false) {
    std::string text;
    YAML::Node n = child(map, key);
    if (!get_string(map, path, key, text, required, false)) return false;
    if (const auto e = core::parse(names, text)) {
      out = *e;
      return true;
    }
    std::string list;
    for (const auto& nv : names) list += (list.empty() ? "" : "|") + std::string(nv.second);
    error(n, join_path(path, key), "must be one of " + list + " (got '" + text + "')");
    return false;
  }

  /// Node-level readers (the value node itself rather than map + key), same reporting rules.
  bool as_double(const YAML::Node& n, const std::string& path, double& out,
                 Range range = Range::any());
  bool as_int(const YAML::Node& n, const std::string& path, int& out, Range range = Range::any());
  bool as_string(const YAML::Node& n, const std::string& path, std::string& out,
                 bool non_empty = true);
  bool as_vec3(const YAML::Node& n, const std::string& path, core::Vec3& out,
               Range range = Range::any());

 private:
  void missing(const YAML::Node& map, const std::string& path, std::string_view key);
  // True (reporting when required or null) when the key is absent or has no value.
  bool absent_or_null(const YAML::Node& map, const std::string& path, std::string_view key,
                      bool required, const char* expected);

  std::string file_;
  std::vector<ConfigError> errors_;
};

/// The YAML node type as a word for messages: "a map", "a list", "a scalar 'x'", "nothing".
std::string describe_node(const YAML::Node& n);

}  // namespace skein::config
