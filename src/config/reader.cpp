// Reader: typed, range-checked reads from YAML nodes with position-carrying errors.
// Not control-loop safe (allocates).
#include <arpa/inet.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "skein/config/loader.hpp"

namespace skein::config {

bool Range::contains(double v) const noexcept {
  if (std::isnan(v)) return false;
  if (lo_open ? !(v > lo) : !(v >= lo)) return false;
  if (hi_open ? !(v < hi) : !(v <= hi)) return false;
  return true;
}

std::string Range::describe() const {
  const bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
  if (has_lo && has_hi)
    return "in " + std::string(lo_open ? "(" : "[") + format_number(lo) + ", " + format_number(hi) +
           (hi_open ? ")" : "]");
  if (has_lo) return std::string(lo_open ? "> " : ">= ") + format_number(lo);
  if (has_hi) return std::string(hi_open ? "< " : "<= ") + format_number(hi);
  return "finite";
}

std::string join_path(const std::string& parent, std::string_view key) {
  if (parent.empty()) return std::string(key);
  return parent + "." + std::string(key);
}

std::string index_path(const std::string& parent, std::size_t i) {
  return parent + "[" + std::to_string(i) + "]";
}

std::string format_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

bool is_ipv4(const std::string& s) noexcept {
  in_addr a{};
  return inet_pton(AF_INET, s.c_str(), &a) == 1;
}

std::string describe_node(const YAML::Node& n) {
  if (!n.IsDefined() || n.IsNull()) return "nothing";
  if (n.IsMap()) return "a map";
  if (n.IsSequence()) return "a list";
  std::string s = n.Scalar();
  if (s.size() > 40) s = s.substr(0, 37) + "...";
  return "'" + s + "'";
}

namespace {

// Levenshtein distance, for "did you mean".
std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

std::string suggestion(std::string_view key, std::span<const std::string_view> allowed) {
  std::string_view best;
  std::size_t best_d = 3;  // suggest only close matches
  for (std::string_view a : allowed) {
    const std::size_t d = edit_distance(key, a);
    if (d < best_d) {
      best_d = d;
      best = a;
    }
  }
  return best.empty() ? std::string() : " (did you mean '" + std::string(best) + "'?)";
}

std::string allowed_list(std::span<const std::string_view> allowed) {
  std::string s;
  for (std::string_view a : allowed) s += (s.empty() ? "" : ", ") + std::string(a);
  return s;
}

}  // namespace

void Reader::error(const YAML::Mark& at, const std::string& path, std::string message) {
  ConfigError e;
  e.file = file_;
  if (!at.is_null() && at.line >= 0) {
    e.line = at.line + 1;
    e.column = at.column + 1;
  }
  e.path = path;
  e.message = std::move(message);
  errors_.push_back(std::move(e));
}

void Reader::error(const YAML::Node& at, const std::string& path, std::string message) {
  YAML::Mark m = YAML::Mark::null_mark();
  try {
    m = at.Mark();
  } catch (const YAML::Exception&) {  // an invalid (zombie) node has no position
  }
  error(m, path, std::move(message));
}

void Reader::append(std::vector<ConfigError> more) {
  for (auto& e : more) errors_.push_back(std::move(e));
}

void Reader::missing(const YAML::Node& map, const std::string& path, std::string_view key) {
  error(map, join_path(path, key), "required key '" + std::string(key) + "' is missing");
}

YAML::Node Reader::child(const YAML::Node& map, std::string_view key) {
  if (map.IsDefined() && map.IsMap()) {
    for (const auto& kv : map)
      if (kv.first.IsScalar() && kv.first.Scalar() == key) return kv.second;
  }
  return YAML::Node(YAML::NodeType::Undefined);
}

YAML::Node Reader::key_node(const YAML::Node& map, std::string_view key) {
  if (map.IsDefined() && map.IsMap()) {
    for (const auto& kv : map)
      if (kv.first.IsScalar() && kv.first.Scalar() == key) return kv.first;
  }
  return YAML::Node(YAML::NodeType::Undefined);
}

bool Reader::absent_or_null(const YAML::Node& map, const std::string& path, std::string_view key,
                            bool required, const char* expected) {
  YAML::Node n = child(map, key);
  if (!n.IsDefined()) {
    if (required) missing(map, path, key);
    return true;
  }
  if (n.IsNull()) {
    error(key_node(map, key), join_path(path, key),
          std::string("has no value (expected ") + expected + ")");
    return true;
  }
  return false;
}

bool Reader::has(const YAML::Node& map, std::string_view key) {
  YAML::Node n = child(map, key);
  return n.IsDefined() && !n.IsNull();
}

bool Reader::check_map(const YAML::Node& node, const std::string& path,
                       std::span<const std::string_view> allowed, bool required) {
  if (!node.IsDefined() || node.IsNull()) {
    if (required) error(node, path, "required section is missing or empty");
    return !required;
  }
  if (!node.IsMap()) {
    error(node, path,
          "expected a map of " + allowed_list(allowed) + ", got " + describe_node(node));
    return false;
  }
  std::vector<std::pair<std::string, YAML::Mark>> seen;
  for (const auto& kv : node) {
    const YAML::Node k = kv.first;
    if (!k.IsScalar()) {
      error(k, path, "keys must be plain names, got " + describe_node(k));
      continue;
    }
    const std::string& name = k.Scalar();
    auto prev =
        std::find_if(seen.begin(), seen.end(), [&](const auto& s) { return s.first == name; });
    if (prev != seen.end()) {
      error(k, join_path(path, name),
            "duplicate key '" + name + "' (first at line " + std::to_string(prev->second.line + 1) +
                ")");
      continue;
    }
    seen.emplace_back(name, k.Mark());
    if (std::find(allowed.begin(), allowed.end(), std::string_view(name)) == allowed.end())
      error(k, join_path(path, name),
            "unknown key '" + name + "'" + suggestion(name, allowed) +
                "; allowed: " + allowed_list(allowed));
  }
  return true;
}

bool Reader::check_sequence(const YAML::Node& node, const std::string& path, std::size_t max_items,
                            bool required) {
  if (!node.IsDefined() || node.IsNull()) {
    if (required) error(node, path, "required list is missing or empty");
    return !required;
  }
  if (!node.IsSequence()) {
    error(node, path, "expected a list, got " + describe_node(node));
    return false;
  }
  if (node.size() > max_items) {
    error(node, path,
          "too many items: " + std::to_string(node.size()) + " (at most " +
              std::to_string(max_items) + ")");
    return false;
  }
  return true;
}

bool Reader::as_double(const YAML::Node& n, const std::string& path, double& out, Range range) {
  if (!n.IsDefined() || n.IsNull()) {
    error(n, path, "has no value (expected a number)");
    return false;
  }
  double v = 0.0;
  if (!n.IsScalar() || !YAML::convert<double>::decode(n, v)) {
    error(n, path, "expected a number, got " + describe_node(n));
    return false;
  }
  if (!std::isfinite(v)) {
    error(n, path, "must be a finite number (got " + n.Scalar() + ")");
    return false;
  }
  if (!range.contains(v)) {
    error(n, path, "must be " + range.describe() + " (got " + format_number(v) + ")");
    return false;
  }
  out = v;
  return true;
}

bool Reader::as_int(const YAML::Node& n, const std::string& path, int& out, Range range) {
  if (!n.IsDefined() || n.IsNull()) {
    error(n, path, "has no value (expected an integer)");
    return false;
  }
  long long v = 0;
  if (!n.IsScalar() || !YAML::convert<long long>::decode(n, v)) {
    error(n, path, "expected an integer, got " + describe_node(n));
    return false;
  }
  if (!range.contains(static_cast<double>(v)) || v < std::numeric_limits<int>::min() ||
      v > std::numeric_limits<int>::max()) {
    error(n, path, "must be an integer " + range.describe() + " (got " + n.Scalar() + ")");
    return false;
  }
  out = static_cast<int>(v);
  return true;
}

bool Reader::as_string(const YAML::Node& n, const std::string& path, std::string& out,
                       bool non_empty) {
  if (!n.IsDefined() || n.IsNull()) {
    if (!non_empty && n.IsDefined()) {  // `key:` with no value: the empty string
      out.clear();
      return true;
    }
    error(n, path, "has no value (expected text)");
    return false;
  }
  if (!n.IsScalar()) {
    error(n, path, "expected text, got " + describe_node(n));
    return false;
  }
  if (non_empty && n.Scalar().empty()) {
    error(n, path, "must not be empty");
    return false;
  }
  out = n.Scalar();
  return true;
}

bool Reader::as_vec3(const YAML::Node& n, const std::string& path, core::Vec3& out, Range range) {
  if (!n.IsDefined() || !n.IsSequence() || n.size() != 3) {
    error(n, path, "expected [x, y, z] (a list of 3 numbers), got " + describe_node(n));
    return false;
  }
  core::Vec3 v;
  bool ok = true;
  for (std::size_t i = 0; i < 3; ++i) ok = as_double(n[i], index_path(path, i), v[i], range) && ok;
  if (ok) out = v;
  return ok;
}

bool Reader::get_double(const YAML::Node& map, const std::string& path, std::string_view key,
                        double& out, Range range, bool required) {
  if (absent_or_null(map, path, key, required, "a number")) return false;
  YAML::Node n = child(map, key);
  return as_double(n, join_path(path, key), out, range);
}

bool Reader::get_int(const YAML::Node& map, const std::string& path, std::string_view key, int& out,
                     Range range, bool required) {
  if (absent_or_null(map, path, key, required, "an integer")) return false;
  YAML::Node n = child(map, key);
  return as_int(n, join_path(path, key), out, range);
}

bool Reader::get_bool(const YAML::Node& map, const std::string& path, std::string_view key,
                      bool& out, bool required) {
  if (absent_or_null(map, path, key, required, "true or false")) return false;
  YAML::Node n = child(map, key);
  bool v = false;
  if (!n.IsScalar() || !YAML::convert<bool>::decode(n, v)) {
    error(n, join_path(path, key), "expected true or false, got " + describe_node(n));
    return false;
  }
  out = v;
  return true;
}

bool Reader::get_string(const YAML::Node& map, const std::string& path, std::string_view key,
                        std::string& out, bool required, bool non_empty) {
  YAML::Node n = child(map, key);
  if (!n.IsDefined() || (non_empty && n.IsNull()))
    if (absent_or_null(map, path, key, required, "text")) return false;
  return as_string(n, join_path(path, key), out, non_empty);
}

bool Reader::get_ipv4(const YAML::Node& map, const std::string& path, std::string_view key,
                      std::string& out, bool required) {
  std::string s;
  if (!get_string(map, path, key, s, required)) return false;
  if (!is_ipv4(s)) {
    error(child(map, key), join_path(path, key),
          "must be an IPv4 address like 192.168.10.11 (got '" + s + "')");
    return false;
  }
  out = s;
  return true;
}

bool Reader::get_degrees(const YAML::Node& map, const std::string& path, std::string_view key,
                         double& out_rad, Range range_deg, bool required) {
  double deg = 0.0;
  if (!get_double(map, path, key, deg, range_deg, required)) return false;
  out_rad = deg * M_PI / 180.0;
  return true;
}

bool Reader::get_vec3(const YAML::Node& map, const std::string& path, std::string_view key,
                      core::Vec3& out, Range range, bool required) {
  if (absent_or_null(map, path, key, required, "[x, y, z]")) return false;
  YAML::Node n = child(map, key);
  return as_vec3(n, join_path(path, key), out, range);
}

}  // namespace skein::config
