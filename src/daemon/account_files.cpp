// /etc/passwd and /etc/group without NSS (see account_files.hpp).
#include "skein/daemon/account_files.hpp"

#include <algorithm>
#include <charconv>
#include <fstream>
#include <sstream>

namespace skein::daemon::accounts {

namespace {

/// The ':'-separated fields of one line.
std::vector<std::string_view> fields(std::string_view line) {
  std::vector<std::string_view> out;
  for (;;) {
    const auto p = line.find(':');
    out.push_back(line.substr(0, p));
    if (p == std::string_view::npos) return out;
    line.remove_prefix(p + 1);
  }
}

/// A decimal id field; nullopt unless it is all digits and fits.
template <typename Id>
std::optional<Id> parse_id(std::string_view s) {
  unsigned long v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc{} || end != s.data() + s.size()) return std::nullopt;
  if (v != static_cast<unsigned long>(static_cast<Id>(v))) return std::nullopt;
  return static_cast<Id>(v);
}

/// Calls `f(fields)` for each line that is neither empty, a comment nor a NIS entry, and has at
/// least `min_fields` fields; stops when `f` returns true.
template <typename F>
void each_entry(std::string_view text, std::size_t min_fields, F f) {
  while (!text.empty()) {
    const auto nl = text.find('\n');
    std::string_view line = text.substr(0, nl);
    text.remove_prefix(nl == std::string_view::npos ? text.size() : nl + 1);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line.empty() || line[0] == '#' || line[0] == '+' || line[0] == '-') continue;
    const auto fs = fields(line);
    if (fs.size() >= min_fields && f(fs)) return;
  }
}

bool lists(std::string_view members, std::string_view user) {
  while (!members.empty()) {
    const auto c = members.find(',');
    if (members.substr(0, c) == user) return true;
    if (c == std::string_view::npos) break;
    members.remove_prefix(c + 1);
  }
  return false;
}

}  // namespace

std::optional<gid_t> group_gid(std::string_view etc_group, std::string_view name) {
  std::optional<gid_t> out;
  each_entry(etc_group, 3, [&](const std::vector<std::string_view>& f) {
    if (f[0] != name) return false;
    out = parse_id<gid_t>(f[2]);
    return out.has_value();
  });
  return out;
}

std::optional<std::string> user_name(std::string_view etc_passwd, uid_t uid) {
  std::optional<std::string> out;
  each_entry(etc_passwd, 4, [&](const std::vector<std::string_view>& f) {
    if (f[0].empty() || parse_id<uid_t>(f[2]) != uid) return false;
    out = std::string(f[0]);
    return true;
  });
  return out;
}

std::vector<gid_t> groups_of_user(std::string_view etc_group, std::string_view user,
                                  gid_t primary_gid) {
  std::vector<gid_t> out{primary_gid};
  each_entry(etc_group, 4, [&](const std::vector<std::string_view>& f) {
    const auto gid = parse_id<gid_t>(f[2]);
    if (gid && lists(f[3], user) && std::find(out.begin(), out.end(), *gid) == out.end())
      out.push_back(*gid);
    return false;
  });
  return out;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  if (!in) return "";
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace skein::daemon::accounts
