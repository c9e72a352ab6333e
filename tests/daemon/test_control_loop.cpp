// ControlStep, the pure per-tick step, with scripted snapshots on a fake clock (fake_lab.hpp).
#include <catch2/catch.hpp>

#include <atomic>
#include <chrono>
#include <cmath>
#include <set>
#include <string>
#include <thread>

#include <time.h>

#include "fake_lab.hpp"
#include "skein/core/frames.hpp"
#include "skein/rt/clock.hpp"
#include "skein/rt/frame_signal.hpp"

using namespace skein;
using core::DroneMode;
using core::FleetState;
using daemon::OpKind;

namespace {
bool has(const daemon::OpReply& r, const char* text) {
  return std::string(r.reason).find(text) != std::string::npos;
}
}  // namespace

TEST_CASE("control step: start -> takeoff actions -> forming -> rc towards the slots") {
  test::FakeLab lab;
  lab.run(0.2);
  CHECK(lab.step().supervisor().state() == FleetState::idle);
  for (std::size_t i = 0; i < 3; ++i) CHECK_FALSE(lab.out().rc[i].stream);

  const auto rep = lab.request(OpKind::start);
  REQUIRE(rep.accepted);
  CHECK(has(rep, "formation tri, trajectory hover"));
  lab.tick();
  CHECK(lab.out().actions[0].action == core::Action::takeoff);  // staggered: the leader first
  CHECK(lab.out().actions[0].seq >= 1);
  for (std::size_t i = 1; i < 3; ++i) CHECK(lab.out().actions[i].action == core::Action::none);
  lab.run(0.6);  // the leader's body rose 0.3 m (0.8 m/s): uav2's takeoff
  CHECK(lab.out().actions[1].action == core::Action::takeoff);
  CHECK(lab.out().actions[2].action == core::Action::none);
  lab.run(1.6);  // uav3's after uav2's body rose; the fake takeoff takes 1 s
  CHECK(lab.out().actions[2].action == core::Action::takeoff);
  REQUIRE(lab.step().supervisor().state() == FleetState::forming);

  // the leader's first rc points at its trajectory's start (hover centre), in its body frame
  lab.tick();
  {
    const auto& rc = lab.out().rc[0];
    REQUIRE(rc.stream);
    const core::Vec3 to = core::Vec3(0, 0, 1.0) - lab.drone(0).p;
    const core::Vec2 body = core::world_to_body(core::Vec2(to.x(), to.y()), lab.drone(0).yaw);
    if (std::abs(body.x()) > 0.2) CHECK((rc.b > 0) == (body.x() > 0));  // forward
    if (std::abs(body.y()) > 0.2) CHECK((rc.a > 0) == (body.y() < 0));  // right = -left
  }
  // the followers fly planned form-up paths to their slots: closer every second, never closer
  // than the minimum separation to anyone (this fake lab tracks almost perfectly)
  double before[3] = {0, 0, 0};
  for (std::size_t i = 1; i < 3; ++i) {
    CHECK(lab.out().views[i].mode == DroneMode::form);
    before[i] = (lab.slot_world(i) - lab.drone(i).p).norm();
  }
  double min_sep = 1e9;
  for (int k = 0; k < 150; ++k) {
    lab.tick();
    for (std::size_t i = 0; i < 3; ++i)
      for (std::size_t j = i + 1; j < 3; ++j)
        min_sep = std::min(min_sep, (lab.drone(i).p - lab.drone(j).p).norm());
  }
  for (std::size_t i = 1; i < 3; ++i)
    CHECK((lab.slot_world(i) - lab.drone(i).p).norm() < before[i]);
  CHECK(min_sep > 0.45);
  // ... and they get there: formation error small once formed up
  lab.run(2.0);
  CHECK(lab.step().supervisor().state() == FleetState::flying);
  lab.run(6.0);
  for (std::size_t i = 1; i < 3; ++i) {
    CHECK((lab.slot_world(i) - lab.drone(i).p).norm() < 0.15);
    CHECK(lab.out().views[i].formation_error < 0.15);
  }
  // the leader sits on its hover trajectory
  CHECK((lab.drone(0).p - core::Vec3(0, 0, 1.0)).norm() < 0.15);
  // every drone logged a tick record this tick
  int ticks = 0;
  for (std::size_t k = 0; k < lab.out().n_logs; ++k)
    if (lab.out().logs[k].type == daemon::LogRecord::Type::tick) ++ticks;
  CHECK(ticks == 3);
}

TEST_CASE("control step: formation switch while flying (assignment + planned transition)") {
  test::FakeLab lab;
  REQUIRE(lab.request(OpKind::start).accepted);
  lab.run(12.0);
  REQUIRE(lab.step().supervisor().state() == FleetState::flying);
  const int column = 1;
  const auto rep = lab.request(OpKind::formation, "column");
  REQUIRE(rep.accepted);
  CHECK(has(rep, "switching to column"));
  CHECK(lab.step().supervisor().state() == FleetState::switching);
  double min_sep = 1e9;
  for (int k = 0; k < 400 && lab.step().supervisor().state() == FleetState::switching; ++k) {
    lab.tick();
    for (std::size_t i = 0; i < 3; ++i)
      for (std::size_t j = i + 1; j < 3; ++j)
        min_sep = std::min(min_sep, (lab.drone(i).p - lab.drone(j).p).norm());
  }
  REQUIRE(lab.step().supervisor().state() == FleetState::flying);
  CHECK(lab.step().formation() == column);
  CHECK(min_sep > 0.4);  // planned >= 0.5 m; tracking lag allowed a little
  // the followers now hold the column's slots (in some assignment)
  const auto& spec = lab.step().config().formations[column];
  for (std::size_t i = 1; i < 3; ++i) {
    bool match = false;
    for (const auto& s : spec.slots)
      match = match || (std::abs(s.lx - lab.step().slot(i).lx) < 1e-9 &&
                        std::abs(s.ly - lab.step().slot(i).ly) < 1e-9);
    CHECK(match);
  }
  lab.run(6.0);
  for (std::size_t i = 1; i < 3; ++i) CHECK((lab.slot_world(i) - lab.drone(i).p).norm() < 0.15);
}

TEST_CASE("control step: impossible requests are refused with a reason, nothing disturbed") {
  test::FakeLab lab;
  lab.run(0.2);
  auto r = lab.request(OpKind::formation, "column");
  CHECK_FALSE(r.accepted);
  CHECK(has(r, "only while flying"));
  r = lab.request(OpKind::start, "nosuch");
  CHECK_FALSE(r.accepted);
  CHECK(has(r, "unknown formation 'nosuch'"));
  r = lab.request(OpKind::start, "", "nosuch");
  CHECK_FALSE(r.accepted);
  CHECK(has(r, "unknown trajectory 'nosuch'"));
  r = lab.request(OpKind::land, "uav9");
  CHECK_FALSE(r.accepted);
  CHECK(has(r, "unknown drone 'uav9'"));
  CHECK(lab.step().supervisor().state() == FleetState::idle);

  REQUIRE(lab.request(OpKind::start).accepted);
  r = lab.request(OpKind::start);
  CHECK_FALSE(r.accepted);
  CHECK(has(r, "cannot start"));
  lab.run(12.0);
  REQUIRE(lab.step().supervisor().state() == FleetState::flying);
  r = lab.request(OpKind::formation, "tri");
  CHECK_FALSE(r.accepted);
  CHECK(has(r, "already in formation tri"));
  r = lab.request(OpKind::formation, "bogus");
  CHECK_FALSE(r.accepted);
  const core::Vec3 before = lab.drone(1).p;
  lab.run(1.0);
  CHECK(lab.step().supervisor().state() == FleetState::flying);
  CHECK((lab.drone(1).p - before).norm() < 0.1);  // still holding its slot
}

TEST_CASE("control step: trajectory change, hold, land one, stop -> all landed -> idle") {
  test::FakeLab lab;
  REQUIRE(lab.request(OpKind::start).accepted);
  lab.run(12.0);
  auto r = lab.request(OpKind::trajectory, "circle");
  REQUIRE(r.accepted);
  CHECK(lab.step().supervisor().state() == FleetState::forming);
  CHECK(lab.step().trajectory() == 1);
  lab.run(8.0);
  CHECK(lab.step().supervisor().state() == FleetState::flying);
  REQUIRE(lab.request(OpKind::hold).accepted);
  lab.tick();
  for (std::size_t i = 0; i < 3; ++i) CHECK(lab.out().views[i].mode == DroneMode::hold);
  REQUIRE(lab.request(OpKind::land, "uav3").accepted);
  lab.run(2.0);
  CHECK(lab.drone(2).flight == core::FlightStatus::landed);
  CHECK(lab.drone(1).flight == core::FlightStatus::flying);
  REQUIRE(lab.request(OpKind::stop).accepted);
  lab.run(2.0);
  for (std::size_t i = 0; i < 3; ++i) CHECK(lab.drone(i).flight == core::FlightStatus::landed);
  lab.run(1.5);
  CHECK(lab.step().supervisor().state() == FleetState::idle);
}

TEST_CASE("control step: reload swaps gains and keeps running, incompatible reload refused") {
  test::FakeLab lab;
  REQUIRE(lab.request(OpKind::start).accepted);
  lab.run(12.0);
  auto nc = test::make_config(3);
  daemon::resolve_generated_formations(*nc);
  nc->control.xy.kp = 30;
  const config::Config* old = &lab.step().config();
  const config::Config* raw = nc.release();
  auto r = lab.request(OpKind::reload, "", "", raw);
  REQUIRE(r.accepted);
  CHECK(r.release == old);  // the replaced config goes back to be freed
  delete r.release;
  CHECK(&lab.step().config() == raw);
  CHECK(lab.step().config().control.xy.kp == 30);
  CHECK(lab.step().supervisor().state() == FleetState::flying);

  auto bad = test::make_config(3);
  daemon::resolve_generated_formations(*bad);
  bad->drones[2].ip = "127.0.0.99";
  const config::Config* bad_raw = bad.release();
  r = lab.request(OpKind::reload, "", "", bad_raw);
  CHECK_FALSE(r.accepted);
  CHECK(has(r, "cannot change the drones"));
  CHECK(r.release == bad_raw);  // refused: this one goes back
  delete r.release;
  CHECK(&lab.step().config() == raw);
}

TEST_CASE("control loop thread: ticks, answers requests on both rings, publishes status") {
  daemon::InlinePlanner planner;
  daemon::ControlStep step(test::make_config(3), planner);
  mocap::PoseBuffer poses(3);
  rt::SpscRing<daemon::OpRequest> requests(8);
  rt::SpscRing<daemon::OpReply> replies(8);
  daemon::FleetStatus status(3);
  daemon::LoopIo io;
  io.poses = &poses;
  io.requests = &requests;
  io.replies = &replies;
  io.status = &status;
  config::LoopConfig lc;
  lc.rate_hz = 200;
  daemon::ControlLoop loop(step, io, lc);
  loop.start();
  const auto wait_for = [](auto pred) {  // pred may consume (a pop): called until true, once
    for (int k = 0; k < 1000; ++k) {
      if (pred()) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return false;
  };

  REQUIRE(wait_for([&] { return loop.heartbeat() > 5; }));
  daemon::OpRequest r;
  r.id = 7;
  r.kind = OpKind::start;
  REQUIRE(requests.push(r));
  daemon::OpReply rep;
  REQUIRE(wait_for([&] { return replies.pop(rep); }));
  CHECK(rep.id == 7);
  CHECK_FALSE(rep.accepted);  // no Tello I/O here: every link is still connecting
  CHECK(has(rep, "link is connecting"));
  r.id = daemon::ControlLoop::kLocalBit | 1;
  r.kind = OpKind::land;
  REQUIRE(loop.push_local(r));
  REQUIRE(wait_for([&] { return loop.pop_local_reply(rep); }));
  CHECK(rep.id == r.id);
  CHECK(has(rep, "nothing is flying"));
  const auto f = status.fleet();
  CHECK(f.tick > 5);
  // The tick's wake-up is published with it (the DDS bridge's publish phase): a past
  // CLOCK_MONOTONIC time, at most a few periods old while the loop runs, and it moves on.
  const std::int64_t now = rt::mono_ns();
  CHECK(f.tick_ns > 0);
  CHECK(f.tick_ns <= now);
  CHECK(now - f.tick_ns < 500'000'000);
  REQUIRE(wait_for([&] { return status.fleet().tick > f.tick; }));
  CHECK(status.fleet().tick_ns > f.tick_ns);
  CHECK(f.state == static_cast<std::uint8_t>(FleetState::idle));
  CHECK(std::string(f.formation) == "tri");
  CHECK(status.drone(0).leader);
  loop.stop();
  const auto beat = loop.heartbeat();
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  CHECK(loop.heartbeat() == beat);  // stopped means stopped
}

TEST_CASE("control loop thread: align_to_mocap starts ticks on frames, and ticks without them") {
  daemon::InlinePlanner planner;
  daemon::ControlStep step(test::make_config(3), planner);
  mocap::PoseBuffer poses(3);
  daemon::LoopIo io;
  io.poses = &poses;
  config::LoopConfig lc;
  lc.rate_hz = 50;
  lc.align_to_mocap = true;
  CHECK_THROWS_AS(daemon::ControlLoop(step, io, lc, 120.0), std::invalid_argument);  // no signal
  rt::FrameSignal frames;
  io.frames = &frames;
  CHECK_THROWS_AS(daemon::ControlLoop(step, io, lc, 40.0), std::invalid_argument);  // mocap slower
  daemon::ControlLoop loop(step, io, lc, 120.0);
  const auto wait_for = [](auto pred) {
    for (int k = 0; k < 1000; ++k) {
      if (pred()) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return false;
  };
  loop.start();
  // No frames at all (a stalled stream): the loop still ticks, each at its window's end.
  REQUIRE(wait_for([&] { return loop.heartbeat() >= 5; }));
  CHECK(loop.aligned_ticks() == 0);
  CHECK(loop.unaligned_ticks() >= 5);

  // Frames every 2 ms (faster than any window): every later tick starts on a frame.
  std::atomic<bool> stop{false};
  std::thread producer([&] {
    while (!stop.load()) {
      timespec ts;
      clock_gettime(CLOCK_MONOTONIC, &ts);
      frames.notify(static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec);
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  });
  const auto unaligned_before = loop.unaligned_ticks();
  REQUIRE(wait_for([&] { return loop.aligned_ticks() >= 20; }));
  stop.store(true);
  producer.join();
  loop.stop();
  INFO("aligned " << loop.aligned_ticks() << ", unaligned since frames began "
                  << loop.unaligned_ticks() - unaligned_before);
  // A tick whose window the (sleeping, descheduled) producer missed falls back; most must not.
  CHECK(loop.unaligned_ticks() - unaligned_before < loop.aligned_ticks());
  CHECK(loop.heartbeat() == loop.aligned_ticks() + loop.unaligned_ticks());
}

TEST_CASE("switch planner thread: a plan comes back with every follower ending on a slot") {
  daemon::ThreadPlanner planner;
  auto req = std::make_unique<daemon::PlanRequest>();
  req->op_id = 42;
  req->formation = 1;
  req->n = 2;
  req->drone[0] = 1;
  req->drone[1] = 2;
  req->start[0] = core::Slot{-0.8, 0.8, 0, 0};
  req->start[1] = core::Slot{-0.8, -0.8, 0, 0};
  for (int k = 0; k < 2; ++k) {
    req->current[k][0] = req->start[k].lx;
    req->current[k][1] = req->start[k].ly;
  }
  req->m = 2;
  req->target[0] = core::Slot{-0.9, 0, 0, 0};
  req->target[1] = core::Slot{-1.8, 0, 0, 0};
  REQUIRE(planner.submit(*req));
  auto res = std::make_unique<daemon::PlanResult>();
  bool got = false;
  for (int k = 0; k < 1000 && !got; ++k) {
    got = planner.poll(*res);
    if (!got) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  REQUIRE(got);
  INFO(res->reason);
  REQUIRE(res->feasible);
  CHECK(res->op_id == 42);
  CHECK(res->n == 2);
  CHECK(res->min_separation_m >= 0.5 - 1e-3);
  std::set<double> ends;
  for (std::size_t k = 0; k < res->n; ++k) ends.insert(res->path[k].end.lx);
  CHECK(ends == std::set<double>{-0.9, -1.8});
  // more followers than slots: refused with a reason
  req->m = 1;
  REQUIRE(planner.submit(*req));
  got = false;
  for (int k = 0; k < 1000 && !got; ++k) {
    got = planner.poll(*res);
    if (!got) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  REQUIRE(got);
  CHECK_FALSE(res->feasible);
  CHECK(std::string(res->reason).find("2 followers but the formation has 1 slots") !=
        std::string::npos);
}

TEST_CASE("control step: a changed mocap binding is a flight-log event, once per change") {
  test::FakeLab lab;
  lab.tick();  // the fake's bodies are bound from the first tick
  const auto binding_events = [&] {
    std::vector<std::pair<int, std::string>> got;
    for (std::size_t k = 0; k < lab.out().n_logs; ++k) {
      const auto& r = lab.out().logs[k];
      if (r.type == daemon::LogRecord::Type::event && std::string(r.event.kind) == "binding")
        got.emplace_back(static_cast<int>(r.drone), std::string(r.event.text));
    }
    return got;
  };
  lab.tick();
  CHECK(binding_events().empty());  // no change, no event
  core::BindingState b;
  b.state = core::BindState::name_missing;
  core::BindingState::set(b.name, "uav2");
  lab.snapshot(1).binding = b;
  lab.tick();
  auto ev = binding_events();
  REQUIRE(ev.size() == 1);
  CHECK(ev[0].first == 1);
  CHECK(ev[0].second == "uav2 mocap body 'uav2' is not in the server's model definitions");
  lab.tick();
  CHECK(binding_events().empty());
  b.state = core::BindState::bound_by_name;
  b.id = 13;
  lab.snapshot(1).binding = b;
  lab.tick();
  ev = binding_events();
  REQUIRE(ev.size() == 1);
  CHECK(ev[0].second == "uav2 bound by name (streaming id 13)");
}
