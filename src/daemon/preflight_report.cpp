// Preflight checks as JSON and as skeinctl's table (preflight_report.hpp).
#include "skein/daemon/preflight_report.hpp"

#include <algorithm>
#include <cstdio>

namespace skein::daemon {

using nlohmann::json;

json preflight_json(std::span<const core::PreflightCheck> checks) {
  json list = json::array();
  for (const core::PreflightCheck& c : checks)
    list.push_back({{"name", c.name},
                    {"drone", c.drone},
                    {"pass", c.pass},
                    {"measured", c.measured},
                    {"advice", c.advice}});
  return {{"pass", core::preflight_pass(checks)},
          {"failures", core::preflight_failures(checks)},
          {"checks", std::move(list)}};
}

namespace {

std::string text(const json& o, const char* key) {
  const auto it = o.find(key);
  return it != o.end() && it->is_string() ? it->get<std::string>() : "?";
}

}  // namespace

std::string format_preflight_table(const json& preflight, bool failed_only) {
  if (!preflight.is_object()) return "preflight: ?\n";
  const auto checks = preflight.find("checks");
  std::string out;
  char line[512];
  // One row, without the padding a passed check's empty advice leaves at the end.
  const auto row = [&out, &line] {
    std::string r = line;
    while (r.size() > 1 && r[r.size() - 2] == ' ') r.erase(r.size() - 2, 1);
    out += r;
  };
  std::snprintf(line, sizeof line, "%-16s %-8s %-7s %-40s %s\n", "check", "drone", "verdict",
                "measured", "advice");
  out += line;
  std::size_t failed = 0, total = 0;
  if (checks != preflight.end() && checks->is_array())
    for (const json& c : *checks) {
      if (!c.is_object()) continue;
      ++total;
      const auto p = c.find("pass");
      const bool pass = p != c.end() && p->is_boolean() && p->get<bool>();
      if (!pass) ++failed;
      if (failed_only && pass) continue;
      const std::string drone = text(c, "drone");
      std::snprintf(line, sizeof line, "%-16s %-8s %-7s %-40s %s\n", text(c, "name").c_str(),
                    drone.empty() ? "-" : drone.c_str(), pass ? "pass" : "FAIL",
                    text(c, "measured").c_str(), pass ? "" : text(c, "advice").c_str());
      row();
    }
  std::snprintf(line, sizeof line, "preflight: %s (%zu of %zu checks failed)\n",
                failed == 0 ? "pass" : "FAIL", failed, total);
  out += line;
  return out;
}

}  // namespace skein::daemon
