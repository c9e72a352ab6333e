#include "skein/daemon/flight_stack.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <stdexcept>
#include <thread>
#include <utility>

#include "skein/config/to_parts.hpp"
#include "skein/core/body_binding.hpp"
#include "skein/core/supervisor.hpp"
#include "skein/rt/clock.hpp"
#include "skein/rt/realtime.hpp"

namespace skein::daemon {

namespace {

std::vector<std::string> drone_names(const config::Config& cfg) {
  std::vector<std::string> names;
  for (const auto& d : cfg.drones) names.push_back(d.name);
  return names;
}

std::unique_ptr<mocap::Source> make_source_or_throw(const config::Config& cfg,
                                                    mocap::PoseBuffer& poses) {
  auto source =
      mocap::make_source(cfg.mocap, config::bindings_for(cfg.drones, cfg.mocap.protocol), poses);
  if (!source) throw std::runtime_error("no mocap backend for the configured protocol");
  return source;
}

FlightLogOptions log_options(const config::Config& cfg) {
  FlightLogOptions lo;
  lo.directory = cfg.flight_log.directory;
  lo.enabled = cfg.flight_log.enabled;
  lo.tick_every = static_cast<std::uint32_t>(cfg.flight_log.tick_every);
  // Room for 16 ticks of every drone's row, its events and timing (the writer drains every
  // ~50 ms, 2.5 ticks at 50 Hz): 8192 slots up to ~500 drones, 16384 at 1000.
  lo.capacity = std::max<std::size_t>(lo.capacity, 16 * (cfg.drones.size() + 2));
  return lo;
}

FlightLogNames log_names(const std::vector<std::string>& names) {
  FlightLogNames ln;
  ln.drones = names;
  ln.fleet_state = [](std::uint8_t v) {
    return std::string(core::to_string(static_cast<core::FleetState>(v)));
  };
  ln.drone_mode = [](std::uint8_t v) {
    return std::string(core::to_string(static_cast<core::DroneMode>(v)));
  };
  return ln;
}

std::unique_ptr<Planner> make_planner(PlannerKind kind) {
  if (kind == PlannerKind::inline_) return std::make_unique<InlinePlanner>();
  return std::make_unique<ThreadPlanner>();
}

}  // namespace

FlightStack::FlightStack(config::Config cfg, FlightStackOptions options)
    : cfg_(std::move(cfg)),
      names_(drone_names(cfg_)),
      on_frame_(std::move(options.on_frame)),
      poses_(cfg_.drones.size()),
      source_(make_source_or_throw(cfg_, poses_)),
      fleet_(config::drone_addresses(cfg_.drones), config::fleet_options(cfg_)),
      requests_(64),
      replies_(64),
      logger_(log_options(cfg_), log_names(names_)),
      status_(cfg_.drones.size()),
      planner_(make_planner(options.planner)),
      ident_(cfg_),
      step_(std::make_unique<config::Config>(cfg_), *planner_, &ident_),
      loop_(step_, loop_io(), cfg_.loop, cfg_.mocap.rate_hz) {
  // Each binding change (bound, missing from the definitions, id/name disagreement) is logged
  // from the receiver thread; the loop reads the state lock-free from the PoseBuffer.
  if (options.on_binding)
    source_->set_on_binding(std::move(options.on_binding));
  else
    source_->set_on_binding([](const std::string& line) { spdlog::warn("{}", line); });
  // Each frame wakes an aligned loop (loop.align_to_mocap); cheap on the receiver thread.
  source_->set_on_frame([this](std::int64_t rx_ns) {
    frames_.notify(rx_ns);
    if (on_frame_) on_frame_(rx_ns);
  });
}

LoopIo FlightStack::loop_io() noexcept {
  LoopIo io;
  io.poses = &poses_;
  io.fleet = &fleet_;
  io.requests = &requests_;
  io.replies = &replies_;
  io.log = &logger_;
  io.status = &status_;
  io.frames = &frames_;
  io.reference = &reference_;
  io.path = &path_;
  io.remote_leader = &remote_leader_;
  if (!cfg_.dds.follower_daemons.empty() && cfg_.dds.remote_leader.empty()) {
    io.followers = followers_.data();
    io.n_followers = std::min(cfg_.dds.follower_daemons.size(), followers_.size());
    io.shared_switch = &shared_switch_;
  }
  // A follower daemon's state for the leader's daemon; the leader's daemon's own followers, in
  // the same form, for its share (a late-joining follower daemon checks against them).
  if (cfg_.dds.enabled) io.follower_state = &follower_state_;
  return io;
}

FlightStack::~FlightStack() {
  stop();
}

void FlightStack::start_io() {
  source_->start();
  fleet_.start();
  if (const int cpu = cfg_.io.cpu; cpu >= 0) {
    if (const int e = fleet_.pin_thread(cpu); e != 0)
      spdlog::warn(
          "io: pinning the asio thread skein-io to CPU {} failed ({}: {}); it runs "
          "unpinned",
          cpu, e, std::strerror(e));
    else
      spdlog::info("io: thread skein-io pinned to CPU {}", cpu);
  }
  if (cfg_.loop.nice != 0) set_chain_nice();
  if (cfg_.loop.sched_fifo) set_chain_fifo();
}

// loop.nice: the frame -> rc chain's CFS weight under SCHED_OTHER (the receiver and the asio
// thread here; the loop sets its own, ControlLoop::start). Refused (no CAP_SYS_NICE for a
// negative value) -> a warning; the daemon runs on at the nice it inherited.
void FlightStack::set_chain_nice() {
  const int nice = cfg_.loop.nice;
  auto say = [nice](const char* what, int e) {
    if (e == 0)
      spdlog::info("{}: nice {}", what, nice);
    else if (e == ENOTSUP)
      spdlog::info("{}: this mocap backend has no receiver thread to renice", what);
    else
      spdlog::warn("{}: nice {} refused ({}); it keeps the nice it inherited (grant CAP_SYS_NICE)",
                   what, nice, std::strerror(e));
  };
  say("mocap receiver skein-mocap", source_->set_nice(nice));
  say("io thread skein-io", fleet_.set_nice(nice));
}

// The whole frame -> rc chain real-time, not only the loop (issue #18): the loop alone at FIFO
// waited behind a SCHED_OTHER receiver and asio thread under load. The loop sets its own
// (ControlLoop::start).
void FlightStack::set_chain_fifo() {
  const rt::ChainPriorities p = rt::chain_priorities(cfg_.loop.priority);
  auto say = [](const char* what, int prio, int e) {
    if (e == 0)
      spdlog::info("{}: SCHED_FIFO priority {}", what, prio);
    else if (e == ENOTSUP)
      spdlog::info("{}: this mocap backend's receiver stays SCHED_OTHER", what);
    else
      spdlog::warn("{}: SCHED_FIFO priority {} refused ({}); it runs SCHED_OTHER", what, prio,
                   std::strerror(e));
  };
  say("mocap receiver skein-mocap", p.mocap, source_->set_fifo(p.mocap));
  say("io thread skein-io", p.io, fleet_.set_fifo(p.io));
}

void FlightStack::start_loop() {
  loop_.start();
}

void FlightStack::stop_loop() {
  loop_.stop();
}

void FlightStack::stop_io() {
  fleet_.stop();
  source_->stop();
}

nlohmann::json FlightStack::status_json() const {
  const tello::Counters c = fleet_.counters();
  const mocap::SourceStats ms = source_->stats();
  const FlightLogStats fl = logger_.stats();
  std::vector<std::pair<std::string, std::uint64_t>> counters = {
      {"tello_unknown_source", c.dropped_unknown_source},
      {"tello_garbage", c.garbage},
      {"tello_stale_replies", c.stale_replies},
      {"tello_timeouts", c.timeouts},
      {"tello_dropped_requests", c.dropped_requests},
      {"tello_send_errors", c.send_errors},
      {"tello_send_syscalls", c.send_syscalls},
      {"tello_wrong_port", c.wrong_port},
      {"tello_oversize", c.oversize},
      {"tello_empty", c.empty},
      {"tello_garbage_replies", c.garbage_replies},
      {"tello_bad_state", c.bad_state},
      {"mocap_malformed", ms.malformed},
      {"mocap_oversize", ms.oversize},
      {"mocap_unknown_source", ms.unknown_source},
      {"mocap_unexpected", ms.unexpected},
      {"mocap_unknown_body", ms.unknown_body},
      {"log_dropped_full", fl.dropped_full},
      {"log_dropped_io", fl.dropped_io},
  };
  // The whole object in one go: the views, the counters, the mocap source's figures and
  // bindings, and the loop's alignment figures (fleet_status.hpp: the schema's one builder).
  const LoopTicks ticks{loop_.aligned_ticks(), loop_.unaligned_ticks()};
  nlohmann::json j = daemon::status_json(status_, names_, counters, &ms, &ticks);
  j["identify"] = ident_.status();
  return j;
}

std::vector<core::PreflightCheck> FlightStack::preflight() const {
  const mocap::SourceStats ms = source_->stats();
  const std::int64_t now = rt::mono_ns();
  const auto age_s = [now](std::int64_t t) { return t > 0 ? (now - t) * 1e-9 : -1.0; };
  std::vector<core::PreflightDrone> drones(names_.size());
  for (std::size_t i = 0; i < names_.size(); ++i) {
    core::PreflightDrone& d = drones[i];
    d.name = names_[i];
    const tello::Telemetry t = fleet_.telemetry(i);
    d.link = t.link;
    d.sdk_mode = t.sdk_mode;
    d.has_state = t.has_state;
    d.state_hz = t.quality.state_hz;
    d.state_stream_s = t.has_state ? std::max(0.0, age_s(t.state_since_ns)) : 0.0;
    d.state_age_s = t.has_state ? age_s(t.last_state_ns) : -1.0;
    d.battery_pct = t.battery;
    d.tof_cm = t.tof_cm;
    d.h_cm = t.h_cm;
    d.identity_problem = tello::identity_problem(t);  // a serial not found, moved or wrong
    d.identity_pending = t.identity == tello::Identity::pending;
    const core::BindingState b = poses_.read_binding(i);
    d.bound = b.bound();
    if (!d.bound) {
      char why[192];
      core::describe(b, why, sizeof why);
      d.binding_problem = why;
    }
    const mocap::BodySample s = poses_.read(i);
    d.has_sample = s.receive_ns > 0;
    d.tracking_valid = s.valid;
    d.sample_age_s = age_s(s.receive_ns);
    d.position = core::Vec3(s.x, s.y, s.z);
    d.orientation = core::Quat(s.qw, s.qx, s.qy, s.qz);
    if (i < ms.bodies.size()) {
      d.mocap_rate_hz = ms.bodies[i].rate_hz;
      d.mocap_latency_ms = ms.bodies[i].latency_ms;
      d.mocap_samples = ms.bodies[i].samples;
    }
  }
  return core::run_preflight(drones, cfg_.preflight, config::preflight_limits(cfg_));
}

std::vector<core::PreflightCheck> FlightStack::preflight_settled() const {
  const auto until =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(cfg_.preflight.settle_s);
  std::vector<core::PreflightCheck> checks = preflight();
  while (core::preflight_settling(checks) && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    checks = preflight();
  }
  return checks;
}

}  // namespace skein::daemon
