// Entry points: parse the YAML, read every section in dependency order, collect all errors.
// Not control-loop safe (allocates, reads files).
#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "sections.hpp"

namespace skein::config {

namespace {

void read_root(Reader& r, const YAML::Node& root, Config& c) {
  if (!root.IsDefined() || root.IsNull()) {
    r.error(YAML::Mark::null_mark(), "", "the config is empty: expected a map of sections");
    return;
  }
  if (!r.check_map(root, "",
                   {"drones", "leader", "mocap", "tello", "loop", "control", "formations",
                    "trajectories", "default_formation", "default_trajectory", "safety",
                    "control_socket", "flight_log", "sim"}))
    return;
  // Order matters: later sections check references to earlier ones.
  const YAML::Node drones = Reader::child(root, "drones");
  if (!drones.IsDefined())
    r.error(root, "drones", "required section 'drones' is missing (the list of drones)");
  else
    detail::read_drones(r, drones, c);
  detail::read_leader(r, root, c);
  detail::read_mocap(r, Reader::child(root, "mocap"), c.mocap);
  detail::read_tello(r, Reader::child(root, "tello"), c.tello);
  detail::read_loop(r, Reader::child(root, "loop"), c.mocap, c.loop);
  detail::read_safety(r, Reader::child(root, "safety"), c.safety);
  const YAML::Node control = Reader::child(root, "control");
  if (!control.IsDefined())
    r.error(root, "control", "required section 'control' is missing (PID gains per axis)");
  else
    detail::read_control(r, control, c.loop, c.control);
  const SafetyConfig& s = c.safety;
  if (c.control.takeoff_altitude_m < s.geofence_min.z() ||
      c.control.takeoff_altitude_m > s.geofence_max.z())
    r.error(Reader::has(control, "takeoff_altitude_m")
                ? Reader::child(control, "takeoff_altitude_m")
                : control,
            "control.takeoff_altitude_m",
            "takeoff altitude " + format_number(c.control.takeoff_altitude_m) +
                " m is outside the geofence's z range [" + format_number(s.geofence_min.z()) +
                ", " + format_number(s.geofence_max.z()) + "]");
  detail::read_formations(r, root, c);
  detail::read_trajectories(r, root, c);
  detail::read_control_socket(r, Reader::child(root, "control_socket"), c.control_socket);
  detail::read_flight_log(r, Reader::child(root, "flight_log"), c.flight_log);
  const YAML::Node sim = Reader::child(root, "sim");
  if (sim.IsDefined()) c.sim = sim;  // validated by skein-sim
}

}  // namespace

LoadResult load_config_string(const std::string& yaml, const std::string& name) {
  LoadResult out;
  Reader r(name);
  try {
    std::vector<YAML::Node> docs;
    try {
      docs = YAML::LoadAll(yaml);
    } catch (const YAML::ParserException& e) {  // includes DeepRecursion
      r.error(e.mark, "", "YAML syntax error: " + e.msg);
      out.errors = r.take_errors();
      return out;
    }
    if (docs.size() > 1) {
      r.error(docs[1], "",
              "the file holds " + std::to_string(docs.size()) + " YAML documents; expected one");
    } else {
      Config c;
      c.source_file = name;
      read_root(r, docs.empty() ? YAML::Node(YAML::NodeType::Undefined) : docs[0], c);
      if (r.ok()) out.config = std::move(c);
    }
  } catch (const std::exception& e) {  // not expected: a YAML or allocation failure mid-read
    r.error(YAML::Mark::null_mark(), "", std::string("cannot read the config: ") + e.what());
    out.config.reset();
  }
  out.errors = r.take_errors();
  // In file order (errors without a position first), as a reader goes through the file.
  std::stable_sort(out.errors.begin(), out.errors.end(),
                   [](const ConfigError& a, const ConfigError& b) {
                     return a.line != b.line ? a.line < b.line : a.column < b.column;
                   });
  if (!out.errors.empty()) out.config.reset();
  return out;
}

LoadResult load_config_file(const std::string& path) {
  auto fail = [&](std::string message) {
    LoadResult out;
    out.errors.push_back(ConfigError{path, 0, 0, "", std::move(message)});
    return out;
  };
  try {
    std::ifstream in(path, std::ios::binary);
    if (!in) return fail(std::string("cannot open the config file: ") + std::strerror(errno));
    std::string text;
    char buf[65536];
    while (in.read(buf, sizeof buf) || in.gcount() > 0) {
      text.append(buf, static_cast<std::size_t>(in.gcount()));
      if (text.size() > kMaxFileBytes)
        return fail("the config file is larger than " + std::to_string(kMaxFileBytes) + " bytes");
    }
    if (in.bad()) return fail(std::string("cannot read the config file: ") + std::strerror(errno));
    return load_config_string(text, path);
  } catch (const std::exception& e) {
    return fail(std::string("cannot read the config file: ") + e.what());
  }
}

std::string format_errors(const std::vector<ConfigError>& errors) {
  std::ostringstream o;
  for (const auto& e : errors) {
    o << e.file;
    if (e.line > 0) o << ':' << e.line << ':' << e.column;
    o << ": ";
    if (!e.path.empty()) o << e.path << ": ";
    o << e.message << '\n';
  }
  return o.str();
}

}  // namespace skein::config
