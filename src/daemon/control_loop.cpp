// The control loop's thread shell (see control_loop.hpp).
#include "skein/daemon/control_loop.hpp"

#include <time.h>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <climits>
#include <cstring>
#include <stdexcept>

#include "skein/daemon/flight_log.hpp"
#include "skein/rt/clock.hpp"
#include "skein/rt/realtime.hpp"

namespace skein::daemon {

ControlLoop::ControlLoop(ControlStep& step, LoopIo io, const LoopOptions& cfg, double mocap_rate_hz)
    : step_(step), io_(io), cfg_(cfg), out_(step.make_outputs()) {
  snap_.assign(step_.size(), DroneSnapshot{});
  ops_.assign(kMaxOpsPerTick, OpRequest{});
  sent_seq_.assign(step_.size(), 0);
  backlog_.assign(16, OpReply{});
  if (!(cfg_.rate_hz > 0.0 && cfg_.rate_hz <= 1000.0))
    throw std::invalid_argument("loop.rate_hz must be in (0, 1000]");
  if (cfg_.align_to_mocap) {
    if (io_.frames == nullptr)
      throw std::invalid_argument("loop.align_to_mocap needs the mocap frame signal");
    if (!(mocap_rate_hz >= cfg_.rate_hz))
      throw std::invalid_argument("loop.align_to_mocap needs mocap.rate_hz >= loop.rate_hz");
    align_half_ns_ = static_cast<std::int64_t>(0.5e9 / mocap_rate_hz);
  }
  waiter_.configure(static_cast<std::int64_t>(1e9 / cfg_.rate_hz), align_half_ns_, io_.frames,
                    std::int64_t{cfg_.frame_spin_us} * 1000);
}

ControlLoop::~ControlLoop() {
  stop();
}

void ControlLoop::start() {
  if (thread_.joinable()) return;
  stop_.store(false);
  go_.store(false);
  tid_.clear();
  thread_ = std::thread([this] { run(); });
  rt::set_thread_name(thread_.native_handle(), "skein-loop");
  if (cfg_.nice != 0) {
    if (const int e = rt::set_nice(tid_.wait(), cfg_.nice); e != 0)
      spdlog::warn(
          "loop: nice {} for skein-loop refused ({}: {}); it keeps the nice it inherited (grant "
          "CAP_SYS_NICE)",
          cfg_.nice, e, std::strerror(e));
    else
      spdlog::info("loop: thread skein-loop at nice {}", cfg_.nice);
  }
  if (cfg_.cpu >= 0) {
    if (const int e = rt::pin_to_cpu(thread_.native_handle(), cfg_.cpu); e != 0)
      spdlog::warn(
          "loop: pinning the loop thread skein-loop to CPU {} failed ({}: {}); it runs "
          "unpinned",
          cfg_.cpu, e, std::strerror(e));
    else
      spdlog::info("loop: thread skein-loop pinned to CPU {}", cfg_.cpu);
  }
  if (cfg_.sched_fifo) {
    if (const int e = rt::lock_memory(); e != 0)
      spdlog::warn("loop: mlockall failed ({}); page faults may delay ticks", std::strerror(e));
    const int rc = rt::set_fifo(thread_.native_handle(), cfg_.priority);
    if (rc != 0)
      spdlog::warn(
          "loop: SCHED_FIFO priority {} refused ({}); running SCHED_OTHER (grant "
          "CAP_SYS_NICE / LimitRTPRIO)",
          cfg_.priority, std::strerror(rc));
    else
      spdlog::info("loop: SCHED_FIFO priority {}", cfg_.priority);
  }
  if (align_half_ns_ > 0)
    spdlog::info(
        "loop: {} Hz, aligned to mocap frames (window +-{:.1f} ms, spinning +-{} us around the "
        "expected frame), {} drones",
        cfg_.rate_hz, static_cast<double>(align_half_ns_) * 1e-6, cfg_.frame_spin_us, step_.size());
  else
    spdlog::info("loop: {} Hz on absolute deadlines, {} drones", cfg_.rate_hz, step_.size());
  go_.store(true, std::memory_order_release);
}

void ControlLoop::stop() {
  stop_.store(true, std::memory_order_release);
  go_.store(true, std::memory_order_release);
  if (thread_.joinable()) thread_.join();
}

void ControlLoop::read_inputs() noexcept {
  if (io_.reference) ref_ = io_.reference->load();
  if (io_.path) {  // a Path is ~10 KB: copied only when the bridge stored a new one
    const std::uint64_t v = io_.path->version();
    if (v != path_version_) {
      while (!io_.path->try_load(path_)) {
      }
      path_version_ = v;
    }
  }
  if (io_.remote_leader) remote_ = io_.remote_leader->load();
  for (std::size_t k = 0; k < io_.n_followers && k < followers_.size(); ++k)
    followers_[k] = io_.followers[k].load();
  for (std::size_t i = 0; i < step_.size(); ++i) {
    DroneSnapshot& d = snap_[i];
    d.pose = io_.poses ? io_.poses->read(i) : mocap::BodySample{};
    d.binding = io_.poses ? io_.poses->read_binding(i) : core::BindingState{};
    if (io_.fleet) {
      const tello::Telemetry tel = io_.fleet->telemetry(i);
      d.link = tel.link;
      d.flight = tel.flight;
      d.battery = tel.battery;
      d.quality = tel.quality;
      d.action = tel.action;
      d.tello.has = tel.has_state;
      d.tello.time_s = static_cast<double>(tel.last_state_ns) * 1e-9;
      d.tello.tof_cm = tel.tof_cm;
      d.tello.h_cm = tel.h_cm;
      d.tello.vgx = tel.vgx;
      d.tello.vgy = tel.vgy;
      d.tello.vgz = tel.vgz;
      d.tello.yaw_deg = tel.yaw_deg;
      std::memcpy(d.address, tel.address, sizeof d.address);
      std::memcpy(d.serial, tel.serial, sizeof d.serial);
      d.identity = tel.identity;
    }
  }
}

std::size_t ControlLoop::take_requests() noexcept {
  std::size_t nops = 0;
  while (nops < kMaxOpsPerTick && io_.requests && io_.requests->pop(ops_[nops])) ++nops;
  while (nops < kMaxOpsPerTick && local_in_.pop(ops_[nops])) ++nops;
  return nops;
}

void ControlLoop::control_and_send(const Snapshot& s, std::int64_t wake_ns) noexcept {
  const std::size_t n = step_.size();
  const double t = static_cast<double>(wake_ns) * 1e-9;
  if (!io_.fleet || cfg_.rc_chunk <= 0) {
    step_.control(s, t, out_);
    if (io_.fleet) send_rc(0, n);
  } else {
    step_.control_fleet(s, t, out_);
    // Chunks of rc_chunk, 2 x rc_chunk, 4 x ...: the io thread sends a drone's rc slower than
    // the loop computes one, so after the first chunk it is always behind, and doubling costs
    // it nothing while it keeps the eventfd writes at ~log2(n / rc_chunk) per tick.
    std::size_t chunk = static_cast<std::size_t>(cfg_.rc_chunk);
    for (std::size_t b = 0; b < n; b += chunk, chunk *= 2) {
      const std::size_t e = std::min(n, b + chunk);
      step_.control_drones(b, e, out_);
      send_rc(b, e);
      if (e < n) io_.fleet->rc_ready(e);  // sent while the next chunk is computed
    }
  }
  if (io_.fleet) io_.fleet->notify(wake_ns);
}

void ControlLoop::send_rc(std::size_t begin, std::size_t end) noexcept {
  for (std::size_t i = begin; i < end; ++i) {
    io_.fleet->set_rc(i, out_.rc[i]);
    const ActionOut& a = out_.actions[i];
    if (a.seq != sent_seq_[i] && a.action != core::Action::none &&
        io_.fleet->request(i, a.action, a.seq))
      sent_seq_[i] = a.seq;
  }
}

// Replies go to the ring they came from (kLocalBit: the daemon's own); those a ring refuses
// wait in the backlog and are retried first next tick.
void ControlLoop::deliver_replies() noexcept {
  auto deliver = [this](const OpReply& r) {
    if (r.id & kLocalBit) return local_out_.push(r);
    return io_.replies != nullptr && io_.replies->push(r);
  };
  std::size_t kept = 0;
  for (std::size_t k = 0; k < n_backlog_; ++k)
    if (!deliver(backlog_[k])) backlog_[kept++] = backlog_[k];
  n_backlog_ = kept;
  for (std::size_t k = 0; k < out_.n_replies; ++k)
    if (!deliver(out_.replies[k])) {
      if (n_backlog_ < backlog_.size())
        backlog_[n_backlog_++] = out_.replies[k];
      else
        ++dropped_replies_;  // a released config in it leaks: the socket is gone or stuck
    }
}

void ControlLoop::log_timing(std::int64_t wake, std::int64_t late, std::int64_t compute,
                             bool overrun) noexcept {
  if (!io_.log) return;
  LogRecord r;
  r.type = LogRecord::Type::timing;
  r.t_ns = wake;
  r.tick = static_cast<std::uint32_t>(heartbeat_.load(std::memory_order_relaxed) + 1);
  r.timing =
      LogRecord::Timing{static_cast<std::int32_t>(std::min<std::int64_t>(late, INT32_MAX)),
                        static_cast<std::int32_t>(std::min<std::int64_t>(compute, INT32_MAX)),
                        overrun, io_.remote_leader ? remote_.source_capture_ns : 0};
  io_.log->push(r);
}

void ControlLoop::publish_status(std::uint64_t beat, std::int64_t wake_ns) noexcept {
  if (beat % 50 == 1) {
    lat_p99_ = lateness_.percentile_us(0.99);
    comp_p99_ = compute_.percentile_us(0.99);
  }
  if (!io_.status) return;
  FleetView& f = out_.fleet;
  f.tick = beat;
  f.tick_ns = wake_ns;
  f.rate_hz = cfg_.rate_hz;
  f.lateness_p99_us = lat_p99_;
  f.compute_p99_us = comp_p99_;
  f.lateness_max_us = lateness_.max_us();
  f.overruns = overruns_;
  f.late_wakeups = late_;
  f.dropped_logs = dropped_logs_;
  f.dropped_replies = dropped_replies_;
  for (std::size_t i = 0; i < step_.size(); ++i) io_.status->publish(i, out_.views[i]);
  io_.status->publish(f);
}

void ControlLoop::run() noexcept {
  tid_.publish();
  rt::set_timer_slack(1000UL);  // 1 us
  while (!go_.load(std::memory_order_acquire)) {
    timespec ts{0, 1'000'000};
    nanosleep(&ts, nullptr);
  }
  const std::int64_t period = waiter_.period_ns();
  waiter_.start(rt::mono_ns());
  while (!stop_.load(std::memory_order_acquire)) {
    const std::int64_t next = waiter_.deadline_ns();
    const rt::TickWake w = waiter_.wait();
    lateness_.add(w.late_ns);
    if (w.late_ns > period / 10) ++late_;
    if (const int ms = stall_ms_.exchange(0); ms > 0) {  // debug only: a deliberate stall
      const timespec st = rt::to_timespec(static_cast<std::int64_t>(ms) * 1'000'000);
      nanosleep(&st, nullptr);
    }

    read_inputs();
    Snapshot s;
    s.now_ns = w.wake_ns;
    s.drones = std::span<const DroneSnapshot>(snap_.data(), step_.size());
    s.requests = std::span<const OpRequest>(ops_.data(), take_requests());
    s.reference = io_.reference ? &ref_ : nullptr;
    s.path = io_.path ? &path_ : nullptr;
    s.remote_leader = io_.remote_leader ? &remote_ : nullptr;
    s.followers = std::span<const core::FollowerSample>(
        followers_.data(), io_.followers ? std::min(io_.n_followers, followers_.size()) : 0);
    control_and_send(s, w.wake_ns);  // the rc out first: records, replies, logs, status after
    step_.record(s, out_);
    if (io_.shared_switch) io_.shared_switch->store(out_.shared_switch);
    if (io_.follower_state) io_.follower_state->store(out_.follower);
    deliver_replies();
    dropped_logs_ += out_.dropped_logs;
    if (io_.log)
      for (std::size_t k = 0; k < out_.n_logs; ++k) io_.log->push(out_.logs[k]);

    const std::int64_t done = rt::mono_ns();
    const std::int64_t compute = done - w.wake_ns;
    compute_.add(compute);
    const bool overrun = done > next + period;
    if (overrun) ++overruns_;
    log_timing(w.wake_ns, w.late_ns, compute, overrun);
    const std::uint64_t beat = heartbeat_.load(std::memory_order_relaxed) + 1;
    publish_status(beat, w.wake_ns);
    heartbeat_.store(beat, std::memory_order_release);

    waiter_.advance(rt::mono_ns());
  }
}

}  // namespace skein::daemon
