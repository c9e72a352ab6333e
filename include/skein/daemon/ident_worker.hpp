// The identification flight, off the loop: a worker thread that takes a finished IdentRecord
// (daemon/ident_flight.hpp), fits every segment (core/identify.hpp's fit_axis), writes the
// calibration file (control.calibration: every drone it identified, plus the drones already
// calibrated in the running config), and keeps the result for `skeinctl status` / `identify`.
// Beside the calibration YAML it writes <calibration>.json: every fit with its standard errors
// and the samples it was fitted to (tools/report plots the fit against the measurement).
// Nothing here runs in the control loop except submit(). Not control-loop safe otherwise.
#pragma once

#include <atomic>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "skein/config/config.hpp"
#include "skein/core/identify.hpp"
#include "skein/daemon/ident_flight.hpp"

namespace skein::daemon {

/// One segment's fit, named.
struct IdentResult {
  std::string drone;
  core::Axis axis = core::Axis::x;
  core::AxisFit fit;
};

/// Fits every segment of `record` (pure; allocates). `names` by drone index.
std::vector<IdentResult> fit_record(const IdentRecord& record,
                                    const std::vector<std::string>& names);

/// The calibration file's text: every drone of `cfg` that has a result or is calibrated already,
/// its model from the results where they are ok, else its current model.
std::string calibration_yaml(const config::Config& cfg, const std::vector<IdentResult>& results);

class IdentWorker final : public IdentSink {
 public:
  /// `cfg`: the running config's drones and calibration path (copied).
  explicit IdentWorker(const config::Config& cfg);
  ~IdentWorker() override;  // stops and joins

  void submit(IdentRecord& record) noexcept override;  // control-loop safe (an atomic store)
  /// The last identification: {"state": "idle"|"fitting"|"done"|"failed", "results": [...],
  /// "written": path, "error": text}. Any thread.
  nlohmann::json status() const;
  /// A config reload: later files are written from this config. Not control-loop safe.
  void set_config(const config::Config& cfg);

 private:
  void run();
  void fit_and_write(IdentRecord& record);

  std::atomic<IdentRecord*> pending_{nullptr};
  std::atomic<bool> stop_{false};
  mutable std::mutex mu_;
  config::Config cfg_;
  nlohmann::json status_ = {{"state", "idle"}};
  std::thread worker_;
};

}  // namespace skein::daemon
