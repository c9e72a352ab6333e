// Private to src/config: one field table per config section. A section's table lists its keys
// once, each with how it is read (a member pointer and its rule: range, enum names, ...) and,
// where a rule ties this key to the section (unicast address, "must be less than" another key),
// a `then` step run right after the key's read — so the errors come in the order they always
// did. read_fields() takes both the unknown-key check (check_map) and the reads from the table;
// cross-section rules stay as code after it. Not control-loop safe (allocates).
#pragma once

#include <yaml-cpp/yaml.h>

#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "skein/config/loader.hpp"
#include "skein/core/enum_names.hpp"

namespace skein::config::detail {

/// Which of a section's keys were read so far, and whether each read was valid.
class Reads {
 public:
  void add(std::string_view key, bool ok) { got_.emplace_back(key, ok); }
  /// Whether `key` was read and valid (false when not yet read).
  bool operator()(std::string_view key) const noexcept {
    for (const auto& [k, ok] : got_)
      if (k == key) return ok;
    return false;
  }

 private:
  std::vector<std::pair<std::string_view, bool>> got_;
};

template <typename S>
struct Field {
  using ReadFn = std::function<bool(Reader&, const YAML::Node&, const std::string&, S&)>;
  using ThenFn =
      std::function<void(Reader&, const YAML::Node&, const std::string&, S&, const Reads&)>;
  std::string_view key;
  ReadFn read;  // the Reader's get_* convention: true when present and valid
  ThenFn then;  // optional: this key's section rules, right after its read

  /// The same field with a rule run right after its read.
  Field with_rule(ThenFn rule) && {
    then = std::move(rule);
    return std::move(*this);
  }
};

template <typename S>
using Fields = std::vector<Field<S>>;

template <typename S>
Field<S> number(std::string_view key, double S::*m, Range range = Range::any(),
                bool required = false) {
  return {key,
          [key, m, range, required](Reader& r, const YAML::Node& n, const std::string& p, S& s) {
            return r.get_double(n, p, key, s.*m, range, required);
          },
          {}};
}
template <typename S>
Field<S> integer(std::string_view key, int S::*m, Range range = Range::any(),
                 bool required = false) {
  return {key,
          [key, m, range, required](Reader& r, const YAML::Node& n, const std::string& p, S& s) {
            return r.get_int(n, p, key, s.*m, range, required);
          },
          {}};
}
template <typename S>
Field<S> port(std::string_view key, int S::*m) {
  return integer(key, m, Range::port());
}
template <typename S>
Field<S> flag(std::string_view key, bool S::*m) {
  return {key,
          [key, m](Reader& r, const YAML::Node& n, const std::string& p, S& s) {
            return r.get_bool(n, p, key, s.*m);
          },
          {}};
}
/// A string (`non_empty` as in Reader::get_string).
template <typename S>
Field<S> text(std::string_view key, std::string S::*m, bool required = false,
              bool non_empty = true) {
  return {
      key,
      [key, m, required, non_empty](Reader& r, const YAML::Node& n, const std::string& p, S& s) {
        return r.get_string(n, p, key, s.*m, required, non_empty);
      },
      {}};
}
template <typename S>
Field<S> ipv4(std::string_view key, std::string S::*m, bool required = false) {
  return {key,
          [key, m, required](Reader& r, const YAML::Node& n, const std::string& p, S& s) {
            return r.get_ipv4(n, p, key, s.*m, required);
          },
          {}};
}
template <typename S>
Field<S> degrees(std::string_view key, double S::*m, Range range_deg) {
  return {key,
          [key, m, range_deg](Reader& r, const YAML::Node& n, const std::string& p, S& s) {
            return r.get_degrees(n, p, key, s.*m, range_deg);
          },
          {}};
}
template <typename S>
Field<S> vec3(std::string_view key, core::Vec3 S::*m, Range range) {
  return {key,
          [key, m, range](Reader& r, const YAML::Node& n, const std::string& p, S& s) {
            return r.get_vec3(n, p, key, s.*m, range);
          },
          {}};
}
/// One of an enum's names (core/enum_names.hpp table).
template <typename S, typename E, std::size_t N>
Field<S> choice(std::string_view key, E S::*m, const core::EnumNames<E, N>& names,
                bool required = false) {
  return {key,
          [key, m, &names, required](Reader& r, const YAML::Node& n, const std::string& p, S& s) {
            return r.get_enum(n, p, key, s.*m, names, required);
          },
          {}};
}
/// A key read by its own code (a value with rules of its own, a sub-map).
template <typename S>
Field<S> custom(std::string_view key, typename Field<S>::ReadFn read) {
  return {key, std::move(read), {}};
}

/// The table's keys, in its order (the unknown-key check's list).
template <typename S>
std::vector<std::string_view> keys_of(const Fields<S>& fields) {
  std::vector<std::string_view> keys;
  keys.reserve(fields.size());
  for (const Field<S>& f : fields) keys.push_back(f.key);
  return keys;
}

/// The unknown-key check over the table's keys (Reader::check_map).
template <typename S>
bool check_fields(Reader& r, const YAML::Node& n, const std::string& p, const Fields<S>& fields,
                  bool required = false) {
  return r.check_map(n, p, keys_of(fields), required);
}

/// Each field's read and then its rule, in table order (after check_fields).
template <typename S>
Reads read_checked_fields(Reader& r, const YAML::Node& n, const std::string& p,
                          const Fields<S>& fields, S& s) {
  Reads got;
  for (const Field<S>& f : fields) {
    got.add(f.key, f.read(r, n, p, s));
    if (f.then) f.then(r, n, p, s, got);
  }
  return got;
}

/// check_fields, then read_checked_fields. Nothing is read (nullopt) when the node is no map,
/// as check_map decides.
template <typename S>
std::optional<Reads> read_fields(Reader& r, const YAML::Node& n, const std::string& p,
                                 const Fields<S>& fields, S& s, bool required = false) {
  if (!check_fields(r, n, p, fields, required)) return std::nullopt;
  return read_checked_fields(r, n, p, fields, s);
}

}  // namespace skein::config::detail
