// The model-based law's config keys (control.predictor, tuning, auto_tuning, model) and the
// calibration file (control.calibration): what parses, what is refused and where the error
// points, and how each drone gets its model (config/calibration.cpp).
#include <stdlib.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "test_loader_helpers.hpp"

using namespace skein::config;
using namespace skein::config::test;
using skein::core::AxisModel;
using skein::core::DroneModel;

namespace {

const std::string kControlEnd = "  yaw: {kp: 70}\n";

// kBase with extra lines at the end of `control:`.
std::string with_control(const std::string& extra) {
  return edit(kBase, kControlEnd, kControlEnd + extra);
}

bool same(const AxisModel& a, const AxisModel& b) {
  return a.k == b.k && a.k_neg == b.k_neg && a.tau_s == b.tau_s && a.delay_s == b.delay_s;
}
bool same(const DroneModel& a, const DroneModel& b) {
  return same(a.x, b.x) && same(a.y, b.y) && same(a.z, b.z) && same(a.yaw, b.yaw);
}

bool has_error(const LoadResult& r, const std::string& path, const std::string& words) {
  for (const auto& e : errors_at(r, path))
    if (e.message.find(words) != std::string::npos) return true;
  return false;
}

// A fresh folder under /tmp, removed with everything in it at scope exit.
struct TempDir {
  std::filesystem::path path;
  TempDir() {
    char tmpl[] = "/tmp/skein-calibration-test-XXXXXX";
    const char* made = ::mkdtemp(tmpl);
    REQUIRE(made != nullptr);
    path = made;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  std::string write(const std::string& name, const std::string& text) const {
    const std::filesystem::path p = path / name;
    std::filesystem::create_directories(p.parent_path());
    std::ofstream(p) << text;
    return p.string();
  }
};

const std::string kCalibration = R"(drones:
  uav2:
    serial: "0TQZH7R"
    x: {k: 0.0151, k_neg: 0.0149, tau_s: 0.41, delay_s: 0.102}
    y: {k: 0.0142, tau_s: 0.38, delay_s: 0.11}
    z: {k: 0.0093, tau_s: 0.45, delay_s: 0.09}
    yaw: {k: 0.016, tau_s: 0.14, delay_s: 0.1}
  uav1:
    yaw: {k: 0.014, tau_s: 0.2, delay_s: 0.12}
)";

// The config with control.model set (so control.model differs from the nominal model) and the
// calibration key; written to dir/conf/skein.yaml.
std::string write_config(const TempDir& dir, const std::string& calibration) {
  return dir.write("conf/skein.yaml",
                   with_control("  model: {x: {k: 0.02, tau_s: 0.5, delay_s: 0.15}}\n"
                                "  calibration: " +
                                calibration + "\n"));
}

}  // namespace

TEST_CASE("control's model-law keys default to the law as written") {
  const LoadResult r = load_config_string(kBase);
  INFO(format_errors(r.errors));
  REQUIRE(r.ok());
  const ControlConfig& c = r.config->control;
  CHECK_FALSE(c.predictor);
  CHECK(c.tuning == TuningMode::manual);
  CHECK(same(c.model, DroneModel{}));
  CHECK(c.calibration.empty());
  CHECK(c.calibration_path.empty());
  CHECK(c.calibration_status.empty());
  for (const DroneConfig& d : r.config->drones) {
    CHECK(same(d.model, DroneModel{}));
    CHECK_FALSE(d.calibrated);
  }
}

TEST_CASE("control.predictor, tuning, auto_tuning and model parse") {
  const LoadResult r = load_config_string(
      with_control("  predictor: true\n"
                   "  tuning: auto\n"
                   "  auto_tuning: {closed_loop_s: 0.25, residual_delay_s: 0.03}\n"
                   "  model:\n"
                   "    x: {k: 0.02, k_neg: 0.018, tau_s: 0.35, delay_s: 0.12}\n"
                   "    yaw: {k: 0.012}\n"));
  INFO(format_errors(r.errors));
  REQUIRE(r.ok());
  const ControlConfig& c = r.config->control;
  CHECK(c.predictor);
  CHECK(c.tuning == TuningMode::auto_);
  CHECK(c.auto_tuning.closed_loop_s == 0.25);
  CHECK(c.auto_tuning.residual_delay_s == 0.03);
  CHECK(same(c.model.x, AxisModel{0.02, 0.018, 0.35, 0.12}));
  // An axis not given keeps the nominal model; a key not given keeps the nominal value.
  const DroneModel nominal;
  CHECK(same(c.model.y, nominal.y));
  CHECK(same(c.model.z, nominal.z));
  CHECK(c.model.yaw.k == 0.012);
  CHECK(c.model.yaw.tau_s == nominal.yaw.tau_s);
  // Without a calibration file every drone flies control.model.
  for (const DroneConfig& d : r.config->drones) {
    CHECK(same(d.model, c.model));
    CHECK_FALSE(d.calibrated);
  }
}

TEST_CASE("control.tuning takes manual or auto") {
  const LoadResult manual = load_config_string(with_control("  tuning: manual\n"));
  REQUIRE(manual.ok());
  CHECK(manual.config->control.tuning == TuningMode::manual);
  const LoadResult bad = load_config_string(with_control("  tuning: simc\n"));
  INFO(format_errors(bad.errors));
  REQUIRE_FALSE(bad.ok());
  CHECK(has_error(bad, "control.tuning", "manual|auto"));
  CHECK(has_error(bad, "control.tuning", "simc"));
}

TEST_CASE("bad model and auto_tuning values are errors naming the key") {
  struct Case {
    const char* extra;
    const char* path;
    const char* words;
  };
  const Case cases[] = {
      {"  model: {x: {k: 0}}\n", "control.model.x.k", "(got 0)"},
      {"  model: {x: {k: -0.01}}\n", "control.model.x.k", "(got -0.01)"},
      {"  model: {y: {delay_s: 1.5}}\n", "control.model.y.delay_s", "(got 1.5)"},
      {"  model: {z: {k_neg: -1}}\n", "control.model.z.k_neg", "(got -1)"},
      {"  model: {yaw: {tau_s: -0.1}}\n", "control.model.yaw.tau_s", "(got -0.1)"},
      {"  model: {x: {k: fast}}\n", "control.model.x.k", "fast"},
      {"  model: {x: {kk: 0.01}}\n", "control.model.x.kk", ""},
      {"  model: {roll: {k: 0.01}}\n", "control.model.roll", ""},
      {"  auto_tuning: {closed_loop_s: 0}\n", "control.auto_tuning.closed_loop_s", "(got 0)"},
      {"  auto_tuning: {residual_delay_s: 2}\n", "control.auto_tuning.residual_delay_s", "(got 2)"},
      {"  predictor: maybe\n", "control.predictor", "maybe"},
  };
  for (const Case& c : cases) {
    const LoadResult r = load_config_string(with_control(c.extra), "bad.yaml");
    INFO(c.extra << format_errors(r.errors));
    REQUIRE_FALSE(r.ok());
    CHECK(has_error(r, c.path, c.words));
    for (const auto& e : errors_at(r, c.path)) {
      CHECK(e.file == "bad.yaml");
      CHECK(e.line > 0);
    }
  }
}

TEST_CASE("the calibration file gives the drones in it their model") {
  const TempDir dir;
  const std::string cal = dir.write("conf/cal/models.yaml", kCalibration);
  // Relative: to the config file's folder (dir/conf), not the working directory.
  const LoadResult r = load_config_file(write_config(dir, "cal/models.yaml"));
  INFO(format_errors(r.errors));
  REQUIRE(r.ok());
  const Config& c = *r.config;
  CHECK(c.control.calibration == "cal/models.yaml");
  CHECK(std::filesystem::equivalent(c.control.calibration_path, cal));
  CHECK(c.control.calibration_status.find("2 of 3") != std::string::npos);
  CHECK(c.control.calibration_status.find(c.control.calibration_path) != std::string::npos);

  const DroneConfig& uav1 = c.drones[static_cast<std::size_t>(c.drone_index("uav1"))];
  const DroneConfig& uav2 = c.drones[static_cast<std::size_t>(c.drone_index("uav2"))];
  const DroneConfig& uav3 = c.drones[static_cast<std::size_t>(c.drone_index("uav3"))];
  CHECK(uav2.calibrated);
  CHECK(same(uav2.model.x, AxisModel{0.0151, 0.0149, 0.41, 0.102}));
  CHECK(same(uav2.model.y, AxisModel{0.0142, 0.0, 0.38, 0.11}));
  CHECK(same(uav2.model.z, AxisModel{0.0093, 0.0, 0.45, 0.09}));
  CHECK(same(uav2.model.yaw, AxisModel{0.016, 0.0, 0.14, 0.1}));
  // An axis the entry leaves out keeps control.model's.
  CHECK(uav1.calibrated);
  CHECK(same(uav1.model.yaw, AxisModel{0.014, 0.0, 0.2, 0.12}));
  CHECK(same(uav1.model.x, c.control.model.x));
  CHECK(c.control.model.x.k == 0.02);
  // A drone not in the file flies control.model.
  CHECK_FALSE(uav3.calibrated);
  CHECK(same(uav3.model, c.control.model));
}

TEST_CASE("an absolute calibration path is taken as it is") {
  const TempDir dir;
  const std::string cal = dir.write("elsewhere/models.yaml", kCalibration);
  const LoadResult r = load_config_file(write_config(dir, cal));
  INFO(format_errors(r.errors));
  REQUIRE(r.ok());
  CHECK(r.config->control.calibration_path == cal);
  CHECK(r.config->drones[1].calibrated);
}

TEST_CASE("a calibration path that is no regular file (a device, a folder) is an error") {
  const TempDir dir;
  for (const std::string& path : {std::string("/dev/null"), dir.path.string()}) {
    const LoadResult r = load_config_file(write_config(dir, path));
    INFO(path << ": " << format_errors(r.errors));
    CHECK_FALSE(r.ok());
    CHECK(format_errors(r.errors).find("not a regular file") != std::string::npos);
  }
}

TEST_CASE("a missing calibration file is no error: control.model and a status") {
  const TempDir dir;
  const LoadResult r = load_config_file(write_config(dir, "cal/none.yaml"));
  INFO(format_errors(r.errors));
  REQUIRE(r.ok());
  const ControlConfig& c = r.config->control;
  CHECK(c.calibration_status.find("not found") != std::string::npos);
  CHECK(c.calibration_status.find(c.calibration_path) != std::string::npos);
  CHECK(c.calibration_path == (dir.path / "conf/cal/none.yaml").string());
  for (const DroneConfig& d : r.config->drones) {
    CHECK_FALSE(d.calibrated);
    CHECK(same(d.model, c.model));
  }
}

TEST_CASE("a calibration entry for a drone the config lacks is an error in that file") {
  const TempDir dir;
  const std::string cal =
      dir.write("conf/models.yaml", kCalibration + "  uav9:\n    x: {k: 0.01}\n");
  const LoadResult r = load_config_file(write_config(dir, "models.yaml"));
  INFO(format_errors(r.errors));
  REQUIRE_FALSE(r.ok());
  const auto errs = errors_at(r, "drones.uav9");
  REQUIRE(errs.size() == 1);
  CHECK(errs[0].file == cal);
  CHECK(errs[0].message.find("uav9") != std::string::npos);
  CHECK(errs[0].line == 10);
}

TEST_CASE("bad values and malformed YAML in the calibration file are errors in that file") {
  const TempDir dir;
  struct Case {
    const char* what;
    std::string text;
    std::string path;
  };
  const Case cases[] = {
      {"k <= 0", "drones:\n  uav2:\n    x: {k: 0}\n", "drones.uav2.x.k"},
      {"delay > 1", "drones:\n  uav2:\n    z: {k: 0.01, delay_s: 3}\n", "drones.uav2.z.delay_s"},
      {"unknown key", "drones:\n  uav2:\n    roll: {k: 0.01}\n", "drones.uav2.roll"},
      {"no drones map", "drones: [uav1, uav2]\n", "drones"},
      {"malformed YAML", "drones:\n  uav2: {x: [\n", ""},
  };
  for (const Case& c : cases) {
    INFO(c.what);
    const std::string cal = dir.write("conf/models.yaml", c.text);
    const LoadResult r = load_config_file(write_config(dir, "models.yaml"));
    INFO(format_errors(r.errors));
    REQUIRE_FALSE(r.ok());
    const auto errs = errors_at(r, c.path);
    REQUIRE_FALSE(errs.empty());
    CHECK(errs[0].file == cal);
    CHECK(format_errors(r.errors).find(cal) != std::string::npos);
  }
}
