// Status JSON building and the skeinctl table (see status.hpp).
#include "skein/daemon/status.hpp"

#include <fmt/format.h>

#include <cmath>

namespace skein::daemon {

using nlohmann::json;

json to_json(const Status& s) {
  json drones = json::array();
  for (const DroneStatus& d : s.drones) {
    drones.push_back({{"name", d.name},
                      {"role", d.role},
                      {"link", d.link},
                      {"flight", d.flight},
                      {"battery", d.battery},
                      {"mocap_age_ms", d.mocap_age_ms},
                      {"position", {d.position[0], d.position[1], d.position[2]}},
                      {"yaw", d.yaw},
                      {"formation_error_m", d.formation_error_m}});
  }
  json counters = json::object();
  for (const auto& [k, v] : s.counters) counters[k] = v;
  return {{"state", s.state},
          {"formation", s.formation},
          {"trajectory", s.trajectory},
          {"loop",
           {{"rate_hz", s.loop.rate_hz},
            {"lateness_p99_us", s.loop.lateness_p99_us},
            {"overruns", s.loop.overruns}}},
          {"counters", counters},
          {"drones", drones}};
}

namespace {

const json* member(const json& j, const char* key) {
  if (!j.is_object()) return nullptr;
  auto it = j.find(key);
  return it == j.end() ? nullptr : &*it;
}

std::string text(const json& j, const char* key) {
  const json* v = member(j, key);
  if (v == nullptr) return "?";
  if (v->is_string()) return v->get<std::string>();
  return v->dump(-1, ' ', false, json::error_handler_t::replace);
}

std::string number(const json& j, const char* key, int decimals) {
  const json* v = member(j, key);
  if (v == nullptr || !v->is_number()) return "?";
  const double x = v->get<double>();
  if (!std::isfinite(x)) return "?";
  return fmt::format("{:.{}f}", x, decimals);
}

}  // namespace

std::string format_status_table(const json& st) {
  std::string out;
  out += fmt::format("state: {}   formation: {}   trajectory: {}\n", text(st, "state"),
                     text(st, "formation"), text(st, "trajectory"));
  const json* loop = member(st, "loop");
  const json empty = json::object();
  const json& l = loop != nullptr ? *loop : empty;
  out += fmt::format("loop:  {} Hz   lateness p99 {} us   overruns {}\n", number(l, "rate_hz", 1),
                     number(l, "lateness_p99_us", 0), number(l, "overruns", 0));
  // Counters: only the non-zero ones (a flood shows as the reasons that grew), "none" if all 0.
  if (const json* c = member(st, "counters"); c != nullptr && c->is_object() && !c->empty()) {
    std::string line;
    for (auto it = c->begin(); it != c->end(); ++it) {
      const json& v = it.value();
      if (v.is_number() && v.get<double>() == 0) continue;
      line +=
          fmt::format(" {}={}", it.key(), v.dump(-1, ' ', false, json::error_handler_t::replace));
    }
    out += "drops:" + (line.empty() ? std::string(" none") : line) + "\n";
  }
  out += fmt::format("{:<10} {:<8} {:<10} {:<10} {:>5} {:>8} {:>22} {:>7} {:>8}\n", "DRONE", "ROLE",
                     "LINK", "FLIGHT", "BATT", "MOCAP", "POSITION (m)", "YAW", "FORM ERR");
  const json* drones = member(st, "drones");
  if (drones == nullptr || !drones->is_array() || drones->empty()) {
    out += "(no drones)\n";
    return out;
  }
  for (const json& d : *drones) {
    std::string pos = "?";
    if (const json* p = member(d, "position"); p != nullptr && p->is_array() && p->size() == 3 &&
                                               (*p)[0].is_number() && (*p)[1].is_number() &&
                                               (*p)[2].is_number()) {
      pos = fmt::format("{:.2f} {:.2f} {:.2f}", (*p)[0].get<double>(), (*p)[1].get<double>(),
                        (*p)[2].get<double>());
    }
    // Negative battery / mocap age mean "unknown" / "never seen" (status.hpp).
    const std::string batt = number(d, "battery", 0);
    std::string age = number(d, "mocap_age_ms", 0);
    const bool neg_batt = !batt.empty() && batt[0] == '-';
    if (!age.empty() && age[0] == '-') age = "never";
    out += fmt::format("{:<10} {:<8} {:<10} {:<10} {:>5} {:>8} {:>22} {:>7} {:>8}\n",
                       text(d, "name"), text(d, "role"), text(d, "link"), text(d, "flight"),
                       batt == "?" || neg_batt ? std::string("?") : batt + "%",
                       age == "?" || age == "never" ? age : age + "ms", pos, number(d, "yaw", 2),
                       number(d, "formation_error_m", 3));
  }
  return out;
}

}  // namespace skein::daemon
