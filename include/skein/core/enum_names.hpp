// One name table per enum, written once and read both ways: `name_of` (enum -> name, for
// to_string, status JSON, CSV, messages) and `parse` (name -> enum, for config and requests).
// A table is a constexpr std::array of {value, name} pairs, e.g.
//   inline constexpr EnumNames<UpAxis, 2> kUpAxisNames{{{UpAxis::Z, "z"}, {UpAxis::Y, "y"}}};
// Its order is the order names are listed in ("must be one of z|y"). `covers(table, last)`
// checks (in a static_assert) that a table over a dense enum 0..last has one entry per
// enumerator, in enumerator order. Everything here is constexpr, noexcept and allocation-free:
// control-loop safe.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string_view>
#include <type_traits>
#include <utility>

namespace skein::core {

template <typename E, std::size_t N>
using EnumNames = std::array<std::pair<E, std::string_view>, N>;

/// The name of `e` in `table`, or `fallback` ("?") when the table has no entry for it. Names
/// written as string literals stay NUL-terminated, so `.data()` is usable as a C string.
/// Control-loop safe.
template <typename E, std::size_t N>
constexpr std::string_view name_of(const EnumNames<E, N>& table, E e,
                                   std::string_view fallback = "?") noexcept {
  for (const auto& [value, name] : table)
    if (value == e) return name;
  return fallback;
}

/// The enumerator named `name` in `table`, if any (exact, case-sensitive). Control-loop safe.
template <typename E, std::size_t N>
constexpr std::optional<E> parse(const EnumNames<E, N>& table, std::string_view name) noexcept {
  for (const auto& [value, n] : table)
    if (n == name) return value;
  return std::nullopt;
}

/// Whether `table` lists every enumerator of a dense enum 0..last once, in enumerator order
/// (for static_assert next to the table). Control-loop safe.
template <typename E, std::size_t N>
constexpr bool covers(const EnumNames<E, N>& table, E last) noexcept {
  using U = std::underlying_type_t<E>;
  if (N != static_cast<std::size_t>(static_cast<U>(last)) + 1) return false;
  for (std::size_t i = 0; i < N; ++i)
    if (static_cast<std::size_t>(static_cast<U>(table[i].first)) != i) return false;
  return true;
}

/// Whether no two entries share a name (for static_assert next to the table). Control-loop safe.
template <typename E, std::size_t N>
constexpr bool names_unique(const EnumNames<E, N>& table) noexcept {
  for (std::size_t i = 0; i < N; ++i)
    for (std::size_t j = i + 1; j < N; ++j)
      if (table[i].second == table[j].second) return false;
  return true;
}

}  // namespace skein::core
