// The identification worker (see ident_worker.hpp).
#include "skein/daemon/ident_worker.hpp"
#include "skein/rt/realtime.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace skein::daemon {

namespace {

// The segment's samples as the fit's two series: every command; the measurements with a new
// capture time only (a tick without a new pose repeats the last one).
void series(const IdentSample* s, std::size_t n, std::vector<core::CommandSample>& cmd,
            std::vector<core::PositionSample>& pos) {
  cmd.clear();
  pos.clear();
  for (std::size_t k = 0; k < n; ++k) {
    cmd.push_back({s[k].t_cmd, s[k].u});
    if (pos.empty() || s[k].t_meas > pos.back().t) pos.push_back({s[k].t_meas, s[k].p});
  }
}

std::string num(double v, int digits) {
  char b[48];
  std::snprintf(b, sizeof b, "%.*g", digits, v);
  return b;
}

nlohmann::json fit_json(const IdentResult& r) {
  const core::AxisFit& f = r.fit;
  nlohmann::json j = {{"drone", r.drone},
                      {"axis", core::name_of(core::kAxisNames, r.axis)},
                      {"ok", f.ok},
                      {"samples", f.samples}};
  if (!f.ok) {
    j["error"] = f.error;
    return j;
  }
  j.update({{"k", f.model.k},
            {"k_neg", f.model.k_neg},
            {"tau_s", f.model.tau_s},
            {"delay_s", f.model.delay_s},
            {"k_sd", f.k_sd},
            {"k_neg_sd", f.k_neg_sd},
            {"tau_sd", f.tau_sd},
            {"delay_sd", f.delay_sd},
            {"rms", f.rms_m}});
  return j;
}

std::string utc_now() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char b[32];
  std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return b;
}

void write_file(const std::string& path, const std::string& text) {
  const std::filesystem::path p(path);
  if (p.has_parent_path()) std::filesystem::create_directories(p.parent_path());
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    out << text;
    if (!out) throw std::runtime_error("cannot write " + tmp);
  }
  std::filesystem::rename(tmp, path);  // readers see the old file or the new one, never half
}

}  // namespace

std::vector<IdentResult> fit_record(const IdentRecord& record,
                                    const std::vector<std::string>& names) {
  std::vector<IdentResult> out;
  std::vector<core::CommandSample> cmd;
  std::vector<core::PositionSample> pos;
  for (std::size_t s = 0; s < record.plan.count; ++s) {
    const core::IdentSegment& seg = record.plan.segments[s];
    IdentResult r;
    r.drone = seg.drone < names.size() ? names[seg.drone] : std::to_string(seg.drone);
    r.axis = seg.axis;
    if (record.disturbed[s]) {
      r.fit.error =
          "disturbed: a supervisor rule took the drone off the law during the segment (not "
          "fitted; identify it again)";
    } else {
      series(record.segment(s), record.count[s], cmd, pos);
      r.fit = core::fit_axis(cmd, pos);
    }
    out.push_back(std::move(r));
  }
  return out;
}

std::string calibration_yaml(const config::Config& cfg, const std::vector<IdentResult>& results) {
  std::ostringstream o;
  o << "# Drone models (core/axis_model.hpp) measured by skeinctl identify; written by skeind at "
    << utc_now()
    << ".\n# k: m/s per rc unit (rad/s for yaw), k_neg: the same for negative "
       "sticks, tau_s, delay_s.\n# The comments give each fit's standard errors and residual; "
       "<this file>.json has the samples.\ndrones:\n";
  for (const config::DroneConfig& d : cfg.drones) {
    core::DroneModel m = d.model;
    bool any = d.calibrated;
    std::string notes[4];
    for (const IdentResult& r : results) {
      if (r.drone != d.name || !r.fit.ok) continue;
      m.axis(r.axis) = r.fit.model;
      any = true;
      const core::AxisFit& f = r.fit;
      notes[static_cast<int>(r.axis)] = "  # sd k " + num(f.k_sd, 2) + " k_neg " +
                                        num(f.k_neg_sd, 2) + " tau " + num(f.tau_sd, 2) + " d " +
                                        num(f.delay_sd, 2) + ", rms " + num(f.rms_m, 2) + ", " +
                                        std::to_string(f.samples) + " samples";
    }
    if (!any) continue;
    o << "  " << d.name << ":\n";
    for (core::Axis a : core::kAllAxes) {
      const core::AxisModel& x = m.axis(a);
      o << "    " << core::name_of(core::kAxisNames, a) << ": {k: " << num(x.k, 6)
        << ", k_neg: " << num(x.k_neg, 6) << ", tau_s: " << num(x.tau_s, 5)
        << ", delay_s: " << num(x.delay_s, 5) << "}" << notes[static_cast<int>(a)] << "\n";
    }
  }
  return o.str();
}

IdentWorker::IdentWorker(const config::Config& cfg) : cfg_(cfg) {
  worker_ = std::thread([this] { run(); });
  rt::set_thread_name(worker_.native_handle(), "skein-ident");
}

IdentWorker::~IdentWorker() {
  stop_.store(true);
  if (worker_.joinable()) worker_.join();
}

void IdentWorker::submit(IdentRecord& record) noexcept {
  pending_.store(&record, std::memory_order_release);
}

nlohmann::json IdentWorker::status() const {
  std::lock_guard<std::mutex> lock(mu_);
  return status_;
}

void IdentWorker::set_config(const config::Config& cfg) {
  std::lock_guard<std::mutex> lock(mu_);
  cfg_ = cfg;
}

void IdentWorker::run() {
  while (!stop_.load()) {
    IdentRecord* r = pending_.exchange(nullptr, std::memory_order_acq_rel);
    if (r == nullptr) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      continue;
    }
    fit_and_write(*r);
    r->busy.store(false, std::memory_order_release);
  }
}

void IdentWorker::fit_and_write(IdentRecord& record) {
  config::Config cfg;
  {
    std::lock_guard<std::mutex> lock(mu_);
    status_ = {{"state", "fitting"}};
    cfg = cfg_;
  }
  std::vector<std::string> names;
  for (const auto& d : cfg.drones) names.push_back(d.name);
  nlohmann::json st = {{"state", "done"}, {"results", nlohmann::json::array()}};
  try {
    const std::vector<IdentResult> results = fit_record(record, names);
    nlohmann::json detail = {{"time", utc_now()}, {"fits", nlohmann::json::array()}};
    bool all_ok = true;
    for (std::size_t s = 0; s < results.size(); ++s) {
      nlohmann::json j = fit_json(results[s]);
      st["results"].push_back(j);
      all_ok = all_ok && results[s].fit.ok;
      nlohmann::json samples = nlohmann::json::array();
      const IdentSample* x = record.segment(s);
      for (std::size_t k = 0; k < record.count[s]; ++k)
        samples.push_back({x[k].t_cmd, x[k].u, x[k].t_meas, x[k].p});
      j["samples"] = std::move(samples);  // [t_cmd, u, t_meas, p]
      // The fitted model at the fit's measurement times (the samples with a new capture time).
      std::vector<core::CommandSample> cmd;
      std::vector<core::PositionSample> pos;
      series(x, record.count[s], cmd, pos);
      nlohmann::json model = nlohmann::json::array();
      for (std::size_t k = 0; k < pos.size() && k < results[s].fit.model_p.size(); ++k)
        model.push_back({pos[k].t, results[s].fit.model_p[k]});
      j["model"] = std::move(model);  // [t_meas, p_model]
      detail["fits"].push_back(std::move(j));
    }
    if (!all_ok) st["state"] = "failed";
    const std::string& path = cfg.control.calibration_path;
    if (path.empty()) {
      st["error"] = "control.calibration is not set: the models were not written";
    } else {
      write_file(path, calibration_yaml(cfg, results));
      write_file(path + ".json", detail.dump(1));
      st["written"] = path;
    }
  } catch (const std::exception& e) {
    st["state"] = "failed";
    st["error"] = e.what();
  }
  std::lock_guard<std::mutex> lock(mu_);
  status_ = std::move(st);
}

}  // namespace skein::daemon
