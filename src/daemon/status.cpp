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

std::string select_drones(json& status, const StatusQuery& q) {
  if (!status.is_object() || !status.contains("drones") || !status["drones"].is_array())
    return "status has no drone list";
  const json& all = status["drones"];
  std::vector<bool> asked(all.size(), q.names.empty());
  for (const std::string& name : q.names) {
    bool found = false;
    for (std::size_t i = 0; i < all.size() && !found; ++i)
      if (const auto it = all[i].find("name"); it != all[i].end() && *it == name)
        asked[i] = found = true;
    if (!found)
      return "unknown drone '" + name + "' (the fleet has " + std::to_string(all.size()) +
             " drones)";
  }
  std::size_t total = 0;
  for (bool a : asked) total += a ? 1 : 0;
  if (q.offset > total)
    return "offset " + std::to_string(q.offset) + " is past the last drone (" +
           std::to_string(total) + " selected)";
  json page = json::array();
  std::size_t k = 0;
  for (std::size_t i = 0; i < all.size(); ++i) {
    if (!asked[i]) continue;
    if (k++ < q.offset) continue;
    if (q.limit != 0 && page.size() >= q.limit) break;
    page.push_back(all[i]);
  }
  const std::size_t returned = page.size();
  status["drones"] = std::move(page);
  status["page"] = {{"total", total}, {"offset", q.offset}, {"returned", returned}};
  return "";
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
  if (const json* a = member(st, "alert"); a != nullptr && a->is_string())
    out += fmt::format("alert: {}\n", a->get<std::string>());
  const json* loop = member(st, "loop");
  const json empty = json::object();
  const json& l = loop != nullptr ? *loop : empty;
  out += fmt::format("loop:  {} Hz   lateness p99 {} us   overruns {}", number(l, "rate_hz", 1),
                     number(l, "lateness_p99_us", 0), number(l, "overruns", 0));
  if (member(l, "aligned_ticks") != nullptr)
    out += fmt::format("   ticks aligned {} / unaligned {}", number(l, "aligned_ticks", 0),
                       number(l, "unaligned_ticks", 0));
  out += "\n";
  if (const json* m = member(st, "mocap"); m != nullptr && m->is_object()) {
    out += fmt::format("mocap: {}   connected {}   frames {}", text(*m, "protocol"),
                       text(*m, "connected"), number(*m, "frames", 0));
    if (const json* p = member(*m, "ping"); p != nullptr && p->is_object())
      out += fmt::format(
          "   ping rtt {} ms (max {}){}", number(*p, "rtt_ms", 1), number(*p, "rtt_max_ms", 1),
          member(*p, "pong_overdue") != nullptr && *member(*p, "pong_overdue") == true
              ? "   NO PONG for >= 3 s"
              : "");
    out += "\n";
  }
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
  if (const json* pg = member(st, "page"); pg != nullptr && pg->is_object())
    out += fmt::format("page: {} drones from #{} of {} selected\n", number(*pg, "returned", 0),
                       number(*pg, "offset", 0), number(*pg, "total", 0));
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
    // An unbound mocap body (missing from the definitions, id/name disagreement): say why.
    if (const json* why = member(d, "mocap_body_problem"); why != nullptr && why->is_string())
      out += fmt::format("  {}: {}\n", text(d, "name"), why->get<std::string>());
  }
  // Link quality (tello::LinkQuality): state datagrams/s (the firmware sends 10), replies lost in
  // % of the last N commands that expect one, round trip p50/p99, and the last action's outcome.
  out += fmt::format("{:<10} {:>8} {:>14} {:>16} {:>8}  {}\n", "LINK", "STATE/S", "LOST % (N)",
                     "RTT p50/p99 ms", "GARBAGE", "LAST ACTION");
  for (const json& d : *drones) {
    const json* q = member(d, "link_quality");
    const json* a = member(d, "action");
    if (q == nullptr && a == nullptr) continue;
    const json& lq = q != nullptr ? *q : empty;
    std::string rtt = "-";
    if (const json* p = member(lq, "rtt_p50_ms"); p != nullptr && p->is_number() && *p >= 0)
      rtt = number(lq, "rtt_p50_ms", 0) + "/" + number(lq, "rtt_p99_ms", 0);
    std::string act = "-";
    if (a != nullptr && text(*a, "action") != "none") {
      act = text(*a, "action") + " " + text(*a, "result");
      if (const std::string e = text(*a, "error"); !e.empty() && e != "?") act += " (" + e + ")";
    }
    out += fmt::format("{:<10} {:>8} {:>14} {:>16} {:>8}  {}\n", text(d, "name"),
                       number(lq, "state_hz", 1),
                       number(lq, "lost_pct", 1) + " (" + number(lq, "lost_window", 0) + ")", rtt,
                       number(lq, "garbage", 0), act);
  }
  return out;
}

}  // namespace skein::daemon
