// Entry points: parse the YAML, read every section in dependency order, collect all errors.
// Not control-loop safe (allocates, reads files).
#include <yaml-cpp/eventhandler.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "sections.hpp"

namespace skein::config {

namespace {

// The documents of a YAML stream, for the "expected one" rule. This replaces YAML::LoadAll,
// which in yaml-cpp 0.7 never returns on some malformed streams (a ',' where a document would
// start, e.g. a top-level line ", x": jbeder/yaml-cpp#1040, fixed upstream by #1319): its
// parser then reports an empty document without consuming the token, again and again,
// allocating a node each time until memory runs out. Found by tests/fuzz/config.cpp. Here a
// document that does not start after the previous one is that case, reported at the token.
class DocumentCounter final : public YAML::EventHandler {
 public:
  std::size_t documents = 0;
  YAML::Mark second;  // where the second document starts
  bool stuck = false;
  YAML::Mark stuck_at;

  void OnDocumentStart(const YAML::Mark& mark) override {
    ++documents;
    if (documents == 2) second = mark;
    if (documents >= 2 && mark.pos <= last_.pos) {
      stuck = true;
      stuck_at = mark;
    }
    last_ = mark;
  }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
  void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
  void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t,
                const std::string&) override {}
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {}
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                  YAML::EmitterStyle::value) override {}
  void OnMapEnd() override {}

 private:
  YAML::Mark last_ = YAML::Mark::null_mark();
};

// Throws YAML::ParserException on a syntax error, like YAML::Load.
DocumentCounter count_documents(const std::string& yaml) {
  std::istringstream in(yaml);
  YAML::Parser parser(in);
  DocumentCounter counter;
  while (!counter.stuck && parser.HandleNextDocument(counter)) {
  }
  return counter;
}

void read_root(Reader& r, const YAML::Node& root, Config& c) {
  if (!root.IsDefined() || root.IsNull()) {
    r.error(YAML::Mark::null_mark(), "", "the config is empty: expected a map of sections");
    return;
  }
  if (!r.check_map(root, "",
                   {"drones", "leader", "mocap", "tello", "loop", "io", "control", "formations",
                    "trajectories", "default_formation", "default_trajectory", "safety",
                    "flight_checks", "preflight", "control_socket", "flight_log", "dds", "sim"}))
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
  detail::check_discovery(r, root, c);
  detail::read_loop(r, Reader::child(root, "loop"), c.mocap, c.loop);
  detail::read_io(r, Reader::child(root, "io"), c.io);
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
  if (control.IsDefined()) detail::read_calibration(r, control, c);
  // dds before formations: a formation may name a follower daemon's drones (dds.follower_daemons).
  detail::read_dds(r, root, c.dds);
  detail::read_formations(r, root, c);
  detail::read_trajectories(r, root, c);
  detail::read_flight_checks(r, Reader::child(root, "flight_checks"), c.flight_checks);
  detail::read_preflight(r, Reader::child(root, "preflight"), c.preflight);
  detail::read_control_socket(r, Reader::child(root, "control_socket"), c.control_socket);
  detail::read_flight_log(r, Reader::child(root, "flight_log"), c.flight_log);
  detail::check_remote_leader(r, root, c);
  // `sim:` is a known key, read and validated by skein-sim itself (sim/sim_config.cpp).
}

}  // namespace

LoadResult load_config_string(const std::string& yaml, const std::string& name) {
  LoadResult out;
  Reader r(name);
  try {
    DocumentCounter shape;
    YAML::Node doc(YAML::NodeType::Undefined);
    try {
      shape = count_documents(yaml);
      if (!shape.stuck && shape.documents == 1) doc = YAML::Load(yaml);
    } catch (const YAML::ParserException& e) {  // includes DeepRecursion
      r.error(e.mark, "", "YAML syntax error: " + e.msg);
      out.errors = r.take_errors();
      return out;
    }
    if (shape.stuck) {
      const auto at = static_cast<std::size_t>(shape.stuck_at.pos);
      const std::string token = at < yaml.size() ? std::string(1, yaml[at]) : std::string("end");
      r.error(shape.stuck_at, "", "YAML syntax error: unexpected '" + token + "'");
    } else if (shape.documents > 1) {
      r.error(
          shape.second, "",
          "the file holds " + std::to_string(shape.documents) + " YAML documents; expected one");
    } else {
      Config c;
      c.source_file = name;
      read_root(r, doc, c);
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

namespace detail {
std::string read_text_file(const std::string& path, std::string& text) {
  try {
    std::ifstream in(path, std::ios::binary);
    if (!in) return std::string("cannot open: ") + std::strerror(errno);
    char buf[65536];
    while (in.read(buf, sizeof buf) || in.gcount() > 0) {
      text.append(buf, static_cast<std::size_t>(in.gcount()));
      if (text.size() > kMaxFileBytes)
        return "larger than " + std::to_string(kMaxFileBytes) + " bytes";
    }
    if (in.bad()) return std::string("cannot read: ") + std::strerror(errno);
    return {};
  } catch (const std::exception& e) {
    return std::string("cannot read: ") + e.what();
  }
}
}  // namespace detail

LoadResult load_config_file(const std::string& path) {
  std::string text;
  const std::string bad = detail::read_text_file(path, text);
  if (!bad.empty()) {
    LoadResult out;
    out.errors.push_back(ConfigError{path, 0, 0, "", "the config file: " + bad});
    return out;
  }
  return load_config_string(text, path);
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
