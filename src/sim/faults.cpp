#include "skein/sim/faults.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <stdexcept>

#include "skein/config/loader.hpp"

namespace skein::sim {

namespace {

std::vector<std::string_view> words(std::string_view s) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t' || s[i] == '\r' || s[i] == '\n')) ++i;
    std::size_t j = i;
    while (j < s.size() && !(s[j] == ' ' || s[j] == '\t' || s[j] == '\r' || s[j] == '\n')) ++j;
    if (j > i) out.push_back(s.substr(i, j - i));
    i = j;
  }
  return out;
}

bool number(std::string_view t, double& v) {
  const char* end = t.data() + t.size();
  auto [p, ec] = std::from_chars(t.data(), end, v);
  return ec == std::errc() && p == end && std::isfinite(v);
}

std::string where(const std::string& file, const YAML::Mark& m) {
  return file + ":" + std::to_string(m.line + 1) + ":" + std::to_string(m.column + 1) + ": ";
}

}  // namespace

std::optional<FaultEvent> parse_fault(std::string_view line, std::string& error) {
  const auto w = words(line);
  if (w.empty()) {
    error = "empty fault line";
    return std::nullopt;
  }
  FaultEvent e;
  const std::string verb(w[0]);
  auto want = [&](std::size_t lo, std::size_t hi, const char* usage) {
    if (w.size() - 1 < lo || w.size() - 1 > hi) {
      error = verb + ": expected " + usage;
      return false;
    }
    return true;
  };
  auto num = [&](std::size_t k, const char* what, double& v) {
    if (!number(w[k], v)) {
      error = verb + ": " + what + " '" + std::string(w[k]) + "' is not a number";
      return false;
    }
    return true;
  };
  auto nonneg = [&](double v, const char* what) {
    if (v < 0) {
      error = verb + ": " + what + " must be >= 0";
      return false;
    }
    return true;
  };
  if (verb == "gust") {
    if (!want(5, 5, "<drone> <ax> <ay> <az> <duration_s>")) return std::nullopt;
    e.kind = FaultKind::gust;
    double a[3];
    for (int k = 0; k < 3; ++k)
      if (!num(2 + k, "acceleration", a[k])) return std::nullopt;
    e.accel = core::Vec3(a[0], a[1], a[2]);
    if (!num(5, "duration", e.duration_s) || !nonneg(e.duration_s, "duration")) return std::nullopt;
  } else if (verb == "loss") {
    if (!want(3, 3, "<drone> commands|replies|state <probability>")) return std::nullopt;
    e.kind = FaultKind::loss;
    if (w[2] == "commands")
      e.direction = LossDirection::commands;
    else if (w[2] == "replies")
      e.direction = LossDirection::replies;
    else if (w[2] == "state")
      e.direction = LossDirection::state;
    else {
      error = "loss: direction '" + std::string(w[2]) + "' is not commands, replies or state";
      return std::nullopt;
    }
    if (!num(3, "probability", e.value)) return std::nullopt;
    if (e.value < 0 || e.value > 1) {
      error = "loss: probability must be in [0, 1]";
      return std::nullopt;
    }
  } else if (verb == "reboot") {
    if (!want(1, 2, "<drone> [silent_s]")) return std::nullopt;
    e.kind = FaultKind::reboot;
    e.duration_s = 3.0;
    if (w.size() == 3 &&
        (!num(2, "silent time", e.duration_s) || !nonneg(e.duration_s, "silent time")))
      return std::nullopt;
  } else if (verb == "occlude") {
    if (!want(2, 2, "<drone> <duration_s>")) return std::nullopt;
    e.kind = FaultKind::occlude;
    if (!num(2, "duration", e.duration_s) || !nonneg(e.duration_s, "duration")) return std::nullopt;
  } else if (verb == "stall") {
    if (!want(1, 1, "<duration_s>")) return std::nullopt;
    e.kind = FaultKind::stall;
    if (!num(1, "duration", e.duration_s) || !nonneg(e.duration_s, "duration")) return std::nullopt;
    return e;
  } else if (verb == "battery") {
    if (!want(2, 2, "<drone> <pct>")) return std::nullopt;
    e.kind = FaultKind::battery;
    if (!num(2, "percent", e.value)) return std::nullopt;
    if (e.value < 0 || e.value > 100) {
      error = "battery: percent must be in [0, 100]";
      return std::nullopt;
    }
  } else if (verb == "reply") {
    if (w.size() < 3) {
      error = "reply: expected <drone> <text|garbage> [count]";
      return std::nullopt;
    }
    e.kind = FaultKind::reply;
    std::size_t last = w.size();
    double c = 0;
    if (w.size() > 3 && number(w.back(), c)) {  // a trailing number is the count
      if (c < 1 || c > 1000 || c != std::floor(c)) {
        error = "reply: count must be a whole number in [1, 1000]";
        return std::nullopt;
      }
      e.count = static_cast<int>(c);
      --last;
    }
    const auto from = w[2].data() - line.data();
    const auto to = w[last - 1].data() + w[last - 1].size() - line.data();
    e.text = std::string(
        line.substr(static_cast<std::size_t>(from), static_cast<std::size_t>(to - from)));
  } else if (verb == "natnet_rename") {
    if (!want(2, 2, "<drone> <new_name>")) return std::nullopt;
    e.kind = FaultKind::natnet_rename;
    e.text = std::string(w[2]);
  } else if (verb == "natnet_ids") {
    if (!want(2, 2, "<drone> <id>")) return std::nullopt;
    e.kind = FaultKind::natnet_id;
    if (!num(2, "streaming id", e.value)) return std::nullopt;
    if (e.value < 0 || e.value > 2147483647.0 || e.value != std::floor(e.value)) {
      error = "natnet_ids: streaming id must be a whole number >= 0";
      return std::nullopt;
    }
  } else if (verb == "dhcp") {
    if (!want(2, 2, "<drone> <ip>")) return std::nullopt;
    e.kind = FaultKind::dhcp;
    e.text = std::string(w[2]);
    if (!is_loopback_ipv4(e.text)) {
      error = "dhcp: '" + e.text + "' is not a loopback IPv4 address (127.x.y.z)";
      return std::nullopt;
    }
  } else if (verb == "swap") {
    if (!want(2, 2, "<droneA> <droneB>")) return std::nullopt;
    e.kind = FaultKind::swap;
    e.other = std::string(w[2]);
    if (e.other == w[1]) {
      error = "swap: a drone cannot swap with itself ('" + e.other + "')";
      return std::nullopt;
    }
  } else if (verb == "hide" || verb == "show") {
    if (!want(1, 1, "<drone>")) return std::nullopt;
    e.kind = verb == "hide" ? FaultKind::hide : FaultKind::show;
  } else if (verb == "place") {
    if (!want(4, 5, "<drone> <x> <y> <z> [yaw_deg]")) return std::nullopt;
    e.kind = FaultKind::place;
    for (int k = 0; k < 3; ++k)
      if (!num(2 + static_cast<std::size_t>(k), "coordinate", e.position[k])) return std::nullopt;
    if (w.size() == 6) {
      double yaw = 0;
      if (!num(5, "yaw", yaw)) return std::nullopt;
      e.yaw_deg = yaw;
    }
  } else if (verb == "up_axis") {
    if (!want(1, 1, "y|z")) return std::nullopt;
    e.kind = FaultKind::up_axis;
    if (w[1] == "y")
      e.up_axis = core::UpAxis::Y;
    else if (w[1] == "z")
      e.up_axis = core::UpAxis::Z;
    else {
      error = "up_axis: '" + std::string(w[1]) + "' is not y or z";
      return std::nullopt;
    }
    return e;
  } else {
    error = "unknown fault '" + verb +
            "' (gust, loss, reboot, occlude, stall, battery, reply, natnet_rename, natnet_ids, "
            "dhcp, swap, hide, show, place, up_axis)";
    return std::nullopt;
  }
  e.drone = std::string(w[1]);
  return e;
}

bool is_loopback_ipv4(const std::string& ip) noexcept {
  return config::is_ipv4(ip) && ip.rfind("127.", 0) == 0;
}

std::vector<FaultEvent> load_scenario(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw std::runtime_error(path + ": cannot open scenario file");
  } catch (const YAML::ParserException& ex) {
    throw std::runtime_error(where(path, ex.mark) + "YAML syntax error: " + ex.msg);
  }
  if (!root.IsMap()) throw std::runtime_error(path + ": scenario must be a map with 'events'");
  const YAML::Node events = root["events"];
  if (!events || !events.IsSequence())
    throw std::runtime_error(where(path, root.Mark()) + "'events' must be a list");
  std::vector<FaultEvent> out;
  for (const auto& ev : events) {
    if (!ev.IsMap()) throw std::runtime_error(where(path, ev.Mark()) + "an event must be a map");
    for (const auto& kv : ev) {
      const std::string k = kv.first.as<std::string>();
      if (k != "at" && k != "do")
        throw std::runtime_error(where(path, kv.first.Mark()) + "unknown key '" + k +
                                 "' (an event has 'at' and 'do')");
    }
    if (!ev["at"] || !ev["do"])
      throw std::runtime_error(where(path, ev.Mark()) + "an event needs 'at' and 'do'");
    double at = 0;
    try {
      at = ev["at"].as<double>();
    } catch (const YAML::Exception&) {
      throw std::runtime_error(where(path, ev["at"].Mark()) + "'at' must be a number (seconds)");
    }
    if (!(at >= 0) || !std::isfinite(at))
      throw std::runtime_error(where(path, ev["at"].Mark()) + "'at' must be >= 0");
    if (!ev["do"].IsScalar())
      throw std::runtime_error(where(path, ev["do"].Mark()) + "'do' must be a fault line");
    std::string err;
    auto f = parse_fault(ev["do"].as<std::string>(), err);
    if (!f) throw std::runtime_error(where(path, ev["do"].Mark()) + err);
    f->at_s = at;
    out.push_back(*f);
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const FaultEvent& a, const FaultEvent& b) { return a.at_s < b.at_s; });
  return out;
}

}  // namespace skein::sim
