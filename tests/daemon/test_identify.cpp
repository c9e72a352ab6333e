// The identification's off-loop side and its operator request: calibration_yaml read back by the
// config loader, IdentWorker end to end (fit, files, status), and ControlStep's `identify`
// (refusals, the open-loop stick on the drone under test, the hand-off, the abort).
#include <catch2/catch.hpp>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "../config/test_loader_helpers.hpp"
#include "fake_lab.hpp"
#include "ident_plant.hpp"
#include "skein/config/loader.hpp"
#include "skein/daemon/ident_worker.hpp"
#include "socket_client.hpp"

using namespace skein;
using core::Axis;
using core::FleetState;
using daemon::OpKind;

namespace {

// kBase (three drones uav1..uav3) with control.calibration set.
std::string with_calibration(const std::string& path) {
  const std::string end = "  yaw: {kp: 70}\n";
  return config::test::edit(config::test::kBase, end, end + "  calibration: " + path + "\n");
}

config::Config load(const std::string& text) {
  config::LoadResult r = config::load_config_string(text);
  INFO(config::format_errors(r.errors));
  REQUIRE(r.ok());
  return *r.config;
}

daemon::IdentResult result(const char* drone, Axis axis, core::AxisModel m, bool ok = true) {
  daemon::IdentResult r;
  r.drone = drone;
  r.axis = axis;
  r.fit.ok = ok;
  r.fit.model = m;
  r.fit.samples = 250;
  r.fit.k_sd = 1e-4;
  r.fit.rms_m = 0.003;
  if (!ok) r.fit.error = "too few samples";
  return r;
}

void check_model(const core::AxisModel& got, const core::AxisModel& want) {
  CHECK(got.k == Approx(want.k).epsilon(1e-5));  // printed with 6 digits
  CHECK(got.k_neg == Approx(want.k_neg).epsilon(1e-5));
  CHECK(got.tau_s == Approx(want.tau_s).epsilon(1e-4));  // 5 digits
  CHECK(got.delay_s == Approx(want.delay_s).epsilon(1e-4));
}

// Waits (a hang guard, not a timing assertion) until the worker is done with the flight's record.
bool wait_fitted(const daemon::IdentFlight& f) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (f.fitting()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

struct RecordingSink final : daemon::IdentSink {
  int calls = 0;
  daemon::IdentRecord* record = nullptr;
  void submit(daemon::IdentRecord& r) noexcept override {
    ++calls;
    record = &r;
  }
};

bool has(const daemon::OpReply& r, const char* text) {
  return std::string(r.reason).find(text) != std::string::npos;
}

bool event_now(const test::FakeLab& lab, const char* text) {
  for (std::size_t k = 0; k < lab.out().n_logs; ++k) {
    const auto& r = lab.out().logs[k];
    if (r.type == daemon::LogRecord::Type::event && std::string(r.event.kind) == "identify" &&
        std::string(r.event.text).find(text) != std::string::npos)
      return true;
  }
  return false;
}

// A FakeLab fleet up and flying (start, then form-up).
void fly(test::FakeLab& lab) {
  lab.run(0.2);
  REQUIRE(lab.request(OpKind::start).accepted);
  lab.run(12.0);
  REQUIRE(lab.step().supervisor().state() == FleetState::flying);
}

}  // namespace

TEST_CASE("identify: calibration_yaml reads back through the loader, fitted axes and flags") {
  const test::TempDir dir;
  const std::string cal = (dir.path / "models.yaml").string();
  const config::Config cfg = load(with_calibration(cal));
  REQUIRE(cfg.control.calibration_path == cal);
  for (const auto& d : cfg.drones) CHECK_FALSE(d.calibrated);

  const core::AxisModel x1{0.0151234, 0.0149876, 0.412345, 0.102345};
  const core::AxisModel y1{0.0162345, 0.0, 0.387654, 0.0987654};
  const core::AxisModel z1{0.0105678, 0.0112345, 0.298765, 0.111111};
  const core::AxisModel w1{0.0143210, 0.0, 0.176543, 0.0876543};
  const core::AxisModel x2{0.0171717, 0.0161616, 0.351515, 0.121212};
  const core::AxisModel bad{-1.0, 0.0, 9.0, 0.9};
  const std::vector<daemon::IdentResult> results = {
      result("uav1", Axis::x, x1), result("uav1", Axis::y, y1),
      result("uav1", Axis::z, z1), result("uav1", Axis::yaw, w1),
      result("uav2", Axis::x, x2), result("uav2", Axis::y, bad, false),
  };
  const std::string text = daemon::calibration_yaml(cfg, results);
  INFO(text);
  std::ofstream(cal) << text;

  const config::Config back = load(with_calibration(cal));
  REQUIRE(back.drones.size() == 3);
  CHECK(back.drones[0].calibrated);
  CHECK(back.drones[1].calibrated);
  CHECK_FALSE(back.drones[2].calibrated);  // not identified: not in the file
  check_model(back.drones[0].model.x, x1);
  check_model(back.drones[0].model.y, y1);
  check_model(back.drones[0].model.z, z1);
  check_model(back.drones[0].model.yaw, w1);
  check_model(back.drones[1].model.x, x2);
  check_model(back.drones[1].model.y, cfg.drones[1].model.y);  // the failed fit: kept
  check_model(back.drones[1].model.z, cfg.drones[1].model.z);
  check_model(back.drones[1].model.yaw, cfg.drones[1].model.yaw);
  check_model(back.drones[2].model.x, back.control.model.x);
  CHECK(back.control.calibration_status.find("2 of 3") != std::string::npos);

  // A later identification of uav3 alone keeps the drones already calibrated.
  const core::AxisModel z3{0.0099, 0.0, 0.33, 0.105};
  const std::string again = daemon::calibration_yaml(back, {result("uav3", Axis::z, z3)});
  std::ofstream(cal) << again;
  const config::Config third = load(with_calibration(cal));
  for (const auto& d : third.drones) CHECK(d.calibrated);
  check_model(third.drones[0].model.x, x1);
  check_model(third.drones[1].model.x, x2);
  check_model(third.drones[2].model.z, z3);
  check_model(third.drones[2].model.x, third.control.model.x);
}

TEST_CASE("identify: the worker fits a flight, writes the YAML and the JSON, says so") {
  const test::TempDir dir;
  const std::string cal = (dir.path / "lab" / "models.yaml").string();  // the folder is made
  const config::Config cfg = load(with_calibration(cal));
  daemon::IdentWorker worker(cfg);
  CHECK(worker.status()["state"] == "idle");

  std::vector<test::FopdtDrone> drones(3);
  drones[0].model.x = {0.016, 0.0, 0.45, 0.12};
  drones[2].model.y = {0.013, 0.0, 0.30, 0.08};
  for (std::size_t i = 0; i < 3; ++i) drones[i].position = core::Vec3(double(i), 0.0, 1.0);
  daemon::IdentFlight f;
  const core::IdentPlan plan = core::make_ident_plan(0b101u, 0b0011u);  // uav1, uav3: x, y
  REQUIRE(test::fly_identification(f, plan, drones, &worker) > 0);
  REQUIRE(wait_fitted(f));

  const nlohmann::json st = worker.status();
  INFO(st.dump(1));
  CHECK(st["state"] == "done");
  CHECK(st["written"] == cal);
  REQUIRE(st["results"].size() == plan.count);
  const char* names[] = {"uav1", "uav1", "uav3", "uav3"};
  for (std::size_t s = 0; s < plan.count; ++s) {
    CHECK(st["results"][s]["drone"] == names[s]);
    CHECK(st["results"][s]["axis"] == (s % 2 == 0 ? "x" : "y"));
    CHECK(st["results"][s]["ok"] == true);
    CHECK(st["results"][s]["samples"].get<int>() > 200);
  }
  CHECK(st["results"][0]["k"].get<double>() == Approx(drones[0].model.x.k).epsilon(0.05));
  CHECK(st["results"][3]["tau_s"].get<double>() == Approx(drones[2].model.y.tau_s).epsilon(0.05));

  REQUIRE(std::filesystem::exists(cal));
  REQUIRE(std::filesystem::exists(cal + ".json"));
  std::ifstream in(cal + ".json");
  const nlohmann::json detail = nlohmann::json::parse(in);
  REQUIRE(detail["fits"].size() == plan.count);
  for (std::size_t s = 0; s < plan.count; ++s) {
    const nlohmann::json& j = detail["fits"][s];
    CHECK(j["drone"] == names[s]);
    for (const char* key : {"k", "k_neg", "tau_s", "delay_s", "k_sd", "tau_sd", "rms"})
      CHECK(j.contains(key));
    REQUIRE(j["samples"].is_array());
    CHECK(j["samples"].size() > 200);
    CHECK(j["samples"][0].size() == 4);  // [t_cmd, u, t_meas, p]
  }

  const config::Config back = load(with_calibration(cal));
  CHECK(back.drones[0].calibrated);
  CHECK_FALSE(back.drones[1].calibrated);
  CHECK(back.drones[2].calibrated);
  CHECK(back.drones[0].model.x.k == Approx(st["results"][0]["k"].get<double>()).epsilon(1e-5));
}

TEST_CASE("identify: without control.calibration the worker says the models were not written") {
  const config::Config cfg = load(config::test::kBase);
  REQUIRE(cfg.control.calibration_path.empty());
  daemon::IdentWorker worker(cfg);
  std::vector<test::FopdtDrone> drones(1);
  daemon::IdentFlight f;
  REQUIRE(test::fly_identification(f, core::make_ident_plan(1u, 0b0100u), drones, &worker) > 0);
  REQUIRE(wait_fitted(f));
  const nlohmann::json st = worker.status();
  INFO(st.dump(1));
  CHECK(st["state"] == "done");
  CHECK_FALSE(st.contains("written"));
  CHECK(st["error"].get<std::string>().find("not written") != std::string::npos);
  REQUIRE(st["results"].size() == 1);
  CHECK(st["results"][0]["axis"] == "z");
}

TEST_CASE("identify: refused unless flying or holding, unknown drones and axes refused") {
  test::FakeLab lab;
  lab.run(0.2);
  auto r = lab.request(OpKind::identify);
  CHECK_FALSE(r.accepted);
  CHECK(has(r, "flying or holding"));
  fly(lab);
  r = lab.request(OpKind::identify, "uav9");
  CHECK_FALSE(r.accepted);
  CHECK(has(r, "no drone 'uav9'"));
  r = lab.request(OpKind::identify, "uav1,nope");
  CHECK_FALSE(r.accepted);
  CHECK(has(r, "no drone 'nope'"));
  r = lab.request(OpKind::identify, "uav2", "x,roll");
  CHECK_FALSE(r.accepted);
  CHECK(has(r, "no axis 'roll'"));
  CHECK_FALSE(lab.out().fleet.identifying);
  r = lab.request(OpKind::identify);  // every drone, every axis
  CHECK(r.accepted);
  CHECK(lab.out().fleet.identifying);
  CHECK(lab.out().fleet.ident_segments == 3 * 4);
  r = lab.request(OpKind::identify, "uav1");
  CHECK_FALSE(r.accepted);
  CHECK(has(r, "running"));
}

TEST_CASE("identify: the drone under test gets the schedule's stick, the record is handed over") {
  RecordingSink sink;
  test::FakeLab lab(3, nullptr, &sink);
  fly(lab);
  const core::IdentParams q;  // handle_identify flies the default schedule
  const int stick = core::to_rc(q.amplitude(Axis::z));
  auto r = lab.request(OpKind::identify, "uav2", "z");
  REQUIRE(r.accepted);
  CHECK(has(r, "1 segments"));
  lab.run(q.lead_s + 0.5 * q.step_s);
  CHECK(lab.out().rc[1].c == stick);
  lab.run(q.step_s);
  CHECK(lab.out().rc[1].c == -stick);

  bool done_event = false;
  for (int k = 0; k < 500 && sink.calls == 0; ++k) {
    lab.tick();
    done_event = done_event || event_now(lab, "flight done");
  }
  REQUIRE(sink.calls == 1);
  CHECK(done_event);
  CHECK_FALSE(lab.out().fleet.identifying);
  const daemon::IdentRecord& rec = *sink.record;
  REQUIRE(rec.plan.count == 1);
  CHECK(rec.plan.segments[0].drone == 1);
  CHECK(rec.plan.segments[0].axis == Axis::z);
  CHECK(rec.count[0] > 200);
  CHECK(rec.busy.load());

  // while the record is being fitted: another identification and a reload wait
  r = lab.request(OpKind::identify, "uav3", "x");
  CHECK_FALSE(r.accepted);
  CHECK(has(r, "fitted"));
  const config::Config same = lab.step().config();
  r = lab.request(OpKind::reload, "", "", &same);
  CHECK_FALSE(r.accepted);
  CHECK(has(r, "identification"));
  sink.record->busy.store(false);
  CHECK(lab.request(OpKind::identify, "uav3", "x").accepted);
}

TEST_CASE("identify: accepted while holding, aborted when the fleet lands, nothing handed over") {
  RecordingSink sink;
  test::FakeLab lab(3, nullptr, &sink);
  fly(lab);
  REQUIRE(lab.request(OpKind::hold).accepted);
  lab.run(0.5);
  REQUIRE(lab.step().supervisor().state() == FleetState::holding);
  REQUIRE(lab.request(OpKind::identify, "uav1", "yaw").accepted);
  lab.run(1.0);
  CHECK(lab.out().fleet.identifying);
  REQUIRE(lab.request(OpKind::stop).accepted);
  bool aborted = event_now(lab, "aborted");
  for (int k = 0; k < 5 && !aborted; ++k) {
    lab.tick();
    aborted = event_now(lab, "aborted");
  }
  CHECK(aborted);
  CHECK_FALSE(lab.out().fleet.identifying);
  lab.run(8.0);
  CHECK(sink.calls == 0);
}

TEST_CASE("identify: a segment whose drone leaves the law (landed alone) is marked, not fitted") {
  RecordingSink sink;
  test::FakeLab lab(3, nullptr, &sink);
  fly(lab);
  REQUIRE(lab.request(OpKind::identify, "uav2", "z").accepted);
  lab.run(1.5);
  REQUIRE(lab.out().fleet.identifying);
  REQUIRE(lab.request(OpKind::land, "uav2").accepted);
  bool marked = event_now(lab, "not fitted");
  for (int k = 0; k < 5 && !marked; ++k) {
    lab.tick();
    marked = event_now(lab, "not fitted");
  }
  CHECK(marked);
  CHECK(lab.step().supervisor().state() == FleetState::flying);  // the others fly on
  lab.run(6.0);
  REQUIRE(sink.calls == 1);          // the flight ends as planned ...
  CHECK(sink.record->disturbed[0]);  // ... with the segment marked: the worker will not fit it
  const auto results = daemon::fit_record(*sink.record, {"uav1", "uav2", "uav3"});
  REQUIRE(results.size() == 1);
  CHECK_FALSE(results[0].fit.ok);
  CHECK(results[0].fit.error.find("disturbed") != std::string::npos);
}
