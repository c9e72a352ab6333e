// control.calibration: the per-drone models that `skeinctl identify` writes, read into each
// drone's DroneConfig::model. The file:
//   drones:
//     uav1:
//       serial: "0TQZH..."        # optional, informational until drones are named by serial
//       x: {k: 0.0151, k_neg: 0.0149, tau_s: 0.41, delay_s: 0.102}
//       y: ...  z: ...  yaw: ...   # each axis optional: an absent one keeps control.model's
// A drone that is not in the file flies control.model. A missing file is not an error (before
// the first identification every drone flies the nominal model; calibration_status says so);
// a malformed one is, reported with the calibration file's own name and positions.
// Not control-loop safe (allocates, reads a file).
#include <filesystem>

#include "sections.hpp"

namespace skein::config::detail {

namespace {
std::string resolve(const std::string& source_file, const std::string& path) {
  const std::filesystem::path p(path);
  if (p.is_absolute() || source_file.empty()) return path;
  return (std::filesystem::path(source_file).parent_path() / p).lexically_normal().string();
}

void read_entries(Reader& r, const YAML::Node& root, Config& c) {
  if (!r.check_map(root, "", {"drones"}, true)) return;
  const YAML::Node drones = Reader::child(root, "drones");
  if (!drones.IsMap()) {
    r.error(drones.IsDefined() ? drones : root, "drones",
            "expected a map of drone names to their models");
    return;
  }
  for (const auto& kv : drones) {
    const std::string name = kv.first.as<std::string>("");
    const std::string p = join_path("drones", name);
    const int i = c.drone_index(name);
    if (i < 0) {
      r.error(kv.first, p, "no drone '" + name + "' in the config's drones");
      continue;
    }
    const YAML::Node entry = kv.second;
    if (!r.check_map(entry, p, {"serial", "x", "y", "z", "yaw"}, true)) continue;
    std::string serial;
    r.get_string(entry, p, "serial", serial, false, false);
    DroneConfig& d = c.drones[static_cast<std::size_t>(i)];
    core::DroneModel m = d.model;
    if (read_model_axes(r, entry, p, m)) {
      d.model = m;
      d.calibrated = true;
    }
  }
}
}  // namespace

void read_calibration(Reader& r, const YAML::Node& control, Config& c) {
  ControlConfig& cc = c.control;
  for (DroneConfig& d : c.drones) {
    d.model = cc.model;
    d.calibrated = false;
  }
  if (cc.calibration.empty()) return;
  cc.calibration_path = resolve(c.source_file, cc.calibration);
  std::error_code ec;
  if (!std::filesystem::exists(cc.calibration_path, ec)) {
    cc.calibration_status = cc.calibration_path +
                            " not found: every drone flies control.model (skeinctl identify "
                            "writes it)";
    return;
  }
  if (!std::filesystem::is_regular_file(cc.calibration_path, ec)) {  // never a FIFO or a device
    r.error(Reader::child(control, "calibration"), "control.calibration",
            cc.calibration_path + ": not a regular file");
    return;
  }
  std::string text;
  const std::string bad = read_text_file(cc.calibration_path, text);
  if (!bad.empty()) {
    r.error(Reader::child(control, "calibration"), "control.calibration",
            cc.calibration_path + ": " + bad);
    return;
  }
  Reader cr(cc.calibration_path);
  try {
    read_entries(cr, YAML::Load(text), c);
  } catch (const std::exception& e) {
    cr.error(YAML::Mark::null_mark(), "", std::string("cannot read the calibration: ") + e.what());
  }
  std::size_t n = 0;
  for (const DroneConfig& d : c.drones) n += d.calibrated ? 1 : 0;
  cc.calibration_status = std::to_string(n) + " of " + std::to_string(c.drones.size()) +
                          " drones from " + cc.calibration_path;
  r.append(cr.take_errors());
}

}  // namespace skein::config::detail
