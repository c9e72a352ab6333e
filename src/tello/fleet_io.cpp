// FleetIo: the asio thread behind the Tello links (see fleet_io.hpp).
#include "skein/tello/fleet_io.hpp"

#include <sys/eventfd.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>
#include <utility>

// After <utility>: asio 1.74's awaitable.hpp uses std::exchange without including it.
#include <boost/asio.hpp>

#include "skein/rt/clock.hpp"
#include "skein/rt/realtime.hpp"
#include "skein/tello/cidr.hpp"
#include "skein/tello/send_batch.hpp"

namespace skein::tello {
namespace asio = boost::asio;
using asio::ip::udp;

namespace {

asio::ip::address_v4 parse_v4(const std::string& text, const std::string& what) {
  boost::system::error_code ec;
  const auto a = asio::ip::make_address_v4(text, ec);
  if (ec) throw std::invalid_argument(what + ": '" + text + "' is not an IPv4 address");
  return a;
}

/// The longest datagram FleetIo sends (the SDK's commands are a few dozen bytes; a longer one is
/// refused and counted in send_errors). Sizes the send batch: 2 x 512 bytes per drone.
constexpr std::size_t kMaxSend = 512;

/// The timer's pass over every drone looks for the loop's notify() after this many drones (at
/// 1000 drones the pass is ~1-2 ms: the tick's rc is not held behind all of it).
constexpr std::size_t kRcCheck = 64;

/// Queues one drone's datagrams on the command socket's send batch (sent when the I/O event that
/// made them ends: Ops::flush). I/O thread only.
class UdpTransport final : public Transport {
 public:
  UdpTransport(SendBatch& batch, std::uint32_t address, unsigned short port)
      : batch_(batch), address_(address), port_(port) {}
  void send(std::string_view d) override { batch_.add(address_, port_, d); }
  void set_address(std::uint32_t address) { address_ = address; }

 private:
  SendBatch& batch_;
  std::uint32_t address_;
  unsigned short port_;
};

/// The discovery sweep's datagrams, on the same batch. I/O thread only.
class SweepUdp final : public SweepTransport {
 public:
  SweepUdp(SendBatch& batch, unsigned short port) : batch_(batch), port_(port) {}
  void send_to(std::uint32_t address, std::string_view d) override {
    batch_.add(address, port_, d);
  }

 private:
  SendBatch& batch_;
  unsigned short port_;
};

}  // namespace

std::string_view identity_name(Identity i) noexcept {
  switch (i) {
    case Identity::unchecked:
      return "unchecked";
    case Identity::pending:
      return "pending";
    case Identity::ok:
      return "ok";
    case Identity::mismatch:
      return "mismatch";
    case Identity::unresolved:
      return "unresolved";
    case Identity::duplicate:
      return "duplicate";
  }
  return "?";
}

const char* identity_problem(const Telemetry& t) noexcept {
  switch (t.identity) {
    case Identity::unchecked:
    case Identity::ok:
      return nullptr;
    case Identity::pending:
      return "identity not yet known: the drone has not answered sn? (wait, or check its link)";
    case Identity::mismatch:
      return t.serial[0] != '\0'
                 ? "the drone at this address reports another serial: fix drones[].ip/serial "
                   "(skeinctl lab scan lists who is where)"
                 : "the drone at this address reports no serial (a plain Tello?): remove "
                   "drones[].serial or fix the ip";
    case Identity::unresolved:
      return "serial not found by the discovery sweep: is the drone on, in station mode and "
             "inside tello.discovery? (skeinctl lab scan)";
    case Identity::duplicate:
      return "two addresses answered this serial: power one off or give drones[].ip";
  }
  return nullptr;
}

Identity identity_verdict(std::string_view configured, std::string_view reported,
                          bool queries_done) noexcept {
  if (configured.empty()) return Identity::unchecked;
  if (!reported.empty()) return reported == configured ? Identity::ok : Identity::mismatch;
  return queries_done ? Identity::mismatch : Identity::pending;
}

struct FleetIo::Impl {
  asio::io_context io;
  udp::socket cmd_sock{io};
  udp::socket state_sock{io};
  asio::steady_timer timer{io};
  asio::posix::stream_descriptor wake{io};
  std::unique_ptr<SendBatch> batch;  // every datagram of the command socket goes out through it
  std::vector<std::unique_ptr<UdpTransport>> transports;
  std::vector<std::unique_ptr<Link>> links;
  std::vector<std::uint64_t> rc_version;
  std::vector<char> dirty;  // per drone: ticked by service(), its Telemetry not yet published
  std::vector<std::pair<std::uint32_t, std::uint32_t>> by_ip;  // (IPv4, drone), sorted
  std::array<char, kMaxDatagram + 1> cmd_buf{}, state_buf{};   // +1: longer ones are seen
  udp::endpoint cmd_from, state_from;
  std::uint64_t wake_value = 0;
  std::uint64_t dropped_unknown = 0, wrong_port = 0, oversize = 0, empty = 0, rx = 0;
  unsigned short drone_port = 0;
  std::chrono::steady_clock::time_point next_tick;
  // Discovery: each drone's current address (0: none yet), the resolution verdict of a drone
  // named by serial alone (unchecked: its Link's sn? decides), the active sweep.
  std::vector<std::uint32_t> addr;
  std::vector<Identity> resolved;
  std::vector<std::uint32_t> discovery_hosts;
  std::unique_ptr<SweepUdp> sweep_tx;
  std::unique_ptr<Sweep> sweep;
  bool sweep_is_scan = false;
  std::vector<std::uint32_t> scan_hosts;
  std::function<void(std::vector<SweptDrone>)> scan_done;
  std::vector<std::pair<std::vector<std::uint32_t>, std::function<void(std::vector<SweptDrone>)>>>
      pending_scans;
  bool want_discovery = false;
  std::int64_t next_discovery_ns = 0;
  std::int64_t discovery_interval_ns = 10'000'000'000;
  std::uint64_t sweep_replies = 0, sweeps = 0;
  LinkParams link_params;

  void rebuild_by_ip() {
    by_ip.clear();
    for (std::size_t i = 0; i < addr.size(); ++i)
      if (addr[i] != 0) by_ip.emplace_back(addr[i], static_cast<std::uint32_t>(i));
    std::sort(by_ip.begin(), by_ip.end());
  }

  int find(const udp::endpoint& from) const noexcept {
    if (!from.address().is_v4()) return -1;
    const std::uint32_t ip = from.address().to_v4().to_uint();
    const auto it = std::lower_bound(by_ip.begin(), by_ip.end(),
                                     std::pair<std::uint32_t, std::uint32_t>{ip, 0});
    return it != by_ip.end() && it->first == ip ? static_cast<int>(it->second) : -1;
  }
};

FleetIo::FleetIo(std::vector<DroneAddress> drones, const FleetOptions& options)
    : drones_(std::move(drones)),
      cfg_(options),
      slots_(std::make_unique<Slot[]>(drones_.size())),
      requests_(std::max<std::size_t>(64, drones_.size() * 4)) {
  std::vector<std::uint32_t> seen;
  for (const auto& d : drones_) {
    if (d.ip.empty() && !d.serial.empty()) continue;  // resolved by the discovery sweep
    const std::uint32_t ip = parse_v4(d.ip, "tello: drone '" + d.name + "' ip").to_uint();
    if (std::find(seen.begin(), seen.end(), ip) != seen.end())
      throw std::invalid_argument("tello: drone '" + d.name + "' ip " + d.ip +
                                  " is used by another drone (replies are told apart by IP)");
    seen.push_back(ip);
  }
  parse_v4(cfg_.local_ip, "tello.local_ip");
  for (int port : {cfg_.command_local_port, cfg_.state_port, cfg_.drone_port})
    if (port < 1 || port > 65535)
      throw std::invalid_argument("tello: port " + std::to_string(port) + " is not 1..65535");
  for (std::size_t i = 0; i < drones_.size(); ++i) {
    Telemetry t;
    t.identity = drones_[i].serial.empty() ? Identity::unchecked : Identity::pending;
    std::snprintf(t.address, sizeof t.address, "%s", drones_[i].ip.c_str());
    slots_[i].telemetry.store(t);
  }
  event_fd_ = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (event_fd_ < 0)
    throw std::runtime_error(std::string("tello: eventfd: ") + std::strerror(errno));
}

FleetIo::~FleetIo() {
  stop();
  if (event_fd_ >= 0) ::close(event_fd_);
}

void FleetIo::start() {
  if (thread_.joinable()) return;
  auto impl = std::make_unique<Impl>();
  Impl& m = *impl;
  const auto local = parse_v4(cfg_.local_ip, "tello.local_ip");
  auto bind = [&](udp::socket& s, int port, const char* what) {
    boost::system::error_code ec;
    s.open(udp::v4(), ec);
    if (!ec) s.bind(udp::endpoint(local, static_cast<unsigned short>(port)), ec);
    if (!ec) s.non_blocking(true, ec);
    if (ec)
      throw std::runtime_error(std::string("tello: cannot bind ") + what + " socket " +
                               cfg_.local_ip + ":" + std::to_string(port) + ": " + ec.message());
  };
  bind(m.cmd_sock, cfg_.command_local_port, "command");
  bind(m.state_sock, cfg_.state_port, "state");
  const int wake_fd = ::dup(event_fd_);
  if (wake_fd < 0) throw std::runtime_error(std::string("tello: dup: ") + std::strerror(errno));
  m.wake.assign(wake_fd);
  m.drone_port = static_cast<unsigned short>(cfg_.drone_port);
  // Room for what one I/O event can make every Link send (an rc and a command each), plus the
  // sweep's; more only costs one more sendmmsg.
  m.batch =
      std::make_unique<SendBatch>(m.cmd_sock.native_handle(), 2 * drones_.size() + 16, kMaxSend);

  const LinkParams lp = LinkParams::from(cfg_);
  m.link_params = lp;
  bool any_serial_only = false;
  for (std::size_t i = 0; i < drones_.size(); ++i) {
    const bool by_serial = drones_[i].ip.empty();
    any_serial_only = any_serial_only || by_serial;
    const std::uint32_t address =
        by_serial ? 0 : asio::ip::make_address_v4(drones_[i].ip).to_uint();
    m.transports.push_back(std::make_unique<UdpTransport>(*m.batch, address, m.drone_port));
    m.links.push_back(std::make_unique<Link>(*m.transports.back(), lp));
    m.rc_version.push_back(slots_[i].rc.version());
    m.addr.push_back(address);
    m.resolved.push_back(by_serial ? Identity::pending : Identity::unchecked);
    m.dirty.push_back(0);
  }
  m.rebuild_by_ip();
  for (const std::string& c : cfg_.discovery) {
    std::string why;
    if (const auto subnet = parse_cidr(c, why)) {
      for (const std::uint32_t h : subnet_hosts(*subnet))  // drones with an ip: never swept
        if (std::find(m.addr.begin(), m.addr.end(), h) == m.addr.end())
          m.discovery_hosts.push_back(h);
    }
  }
  m.sweep_tx = std::make_unique<SweepUdp>(*m.batch, m.drone_port);
  m.want_discovery = any_serial_only;
  if (std::isfinite(cfg_.discovery_interval_s) && cfg_.discovery_interval_s > 0)
    m.discovery_interval_ns = static_cast<std::int64_t>(cfg_.discovery_interval_s * 1e9);
  impl_ = std::move(impl);

  // Everything below runs on the I/O thread only; none of it allocates per datagram.
  struct Ops {
    FleetIo& f;
    Impl& m;

    void publish(std::size_t i) const noexcept {
      const Link& l = *m.links[i];
      const StateSample& s = l.last_state();
      Telemetry t;
      t.link = l.link_state();
      t.flight = l.flight();
      t.sdk_mode = l.sdk_mode();
      t.found_flying = l.found_flying();
      t.has_state = l.has_state();
      t.battery = l.battery();
      t.h_cm = s.h;
      t.tof_cm = s.tof;
      t.pitch_deg = s.pitch;
      t.roll_deg = s.roll;
      t.yaw_deg = s.yaw;
      t.vgx = s.vgx;
      t.vgy = s.vgy;
      t.vgz = s.vgz;
      t.templ_c = s.templ;
      t.temph_c = s.temph;
      t.last_state_ns = l.last_state_ns();
      t.state_since_ns = l.state_since_ns();
      t.last_reply_ns = l.last_reply_ns();
      t.action = l.action_status();
      t.quality = l.quality(rt::mono_ns());
      if (m.addr[i] != 0) {
        const auto a = asio::ip::address_v4(m.addr[i]).to_bytes();
        std::snprintf(t.address, sizeof t.address, "%u.%u.%u.%u", a[0], a[1], a[2], a[3]);
      }
      std::memcpy(t.serial, l.serial(), std::strlen(l.serial()));
      t.sdk_version = l.sdk_version();
      t.wifi_snr = l.wifi_snr();
      t.identity = m.resolved[i] != Identity::unchecked
                       ? m.resolved[i]
                       : identity_verdict(f.drones_[i].serial, l.serial(), l.identity_done());
      f.slots_[i].telemetry.store(t);
    }
    void publish_counters() const noexcept {
      Counters c;
      c.dropped_unknown_source = m.dropped_unknown;
      c.wrong_port = m.wrong_port;
      c.oversize = m.oversize;
      c.empty = m.empty;
      c.rx = m.rx;
      const SendBatch::Stats& b = m.batch->stats();
      c.send_errors = b.errors;
      c.send_syscalls = b.syscalls;
      c.sweep_replies = m.sweep_replies;
      c.sweeps = m.sweeps;
      c.dropped_requests = f.dropped_requests_.load(std::memory_order_relaxed);
      for (const auto& l : m.links) {
        const LinkCounters& lc = l->counters();
        c.garbage_replies += lc.garbage;
        c.bad_state += lc.bad_state;
        c.garbage += lc.garbage + lc.bad_state;
        c.stale_replies += lc.stale_replies;
        c.timeouts += lc.timeouts;
        c.tx += lc.tx;
      }
      f.counters_.store(c);
    }
    /// The loop's notify() since the last rc pass: its rc (and requests) out now, before the
    /// work this event was for (issue #18: the batch never waits behind receive work).
    void rc_first(std::int64_t now) const noexcept {
      if (!f.rc_due_.exchange(false, std::memory_order_acq_rel)) return;
      rc_pass(now);
    }
    /// One rc pass after a notify() (its flag taken): the mailboxes read and their rc sent
    /// (send_now), then the notified tick marked sent and the hook told (rc_sent_tick_ns()).
    void rc_pass(std::int64_t now) const noexcept {
      const std::int64_t tick = f.notified_ns_.load(std::memory_order_acquire);
      service(now, false, m.links.size());
      send_now();
      if (tick == f.rc_sent_ns_.load(std::memory_order_relaxed)) return;  // told already
      f.rc_sent_ns_.store(tick, std::memory_order_release);
      f.hook_busy_.store(true);  // seq_cst with set_rc_sent_hook's store and load
      if (RcSentHook* h = f.hook_.load()) h->rc_sent();
      f.hook_busy_.store(false, std::memory_order_release);
    }
    /// What service() queued goes out (one sendmmsg per 1024), THEN the ticked drones' Telemetry
    /// is published: at 1000 drones the publishing is most of the pass, and the rc batch does
    /// not wait for it.
    void send_now() const noexcept {
      m.batch->flush();
      for (std::size_t i = 0; i < m.dirty.size(); ++i)
        if (m.dirty[i]) {
          m.dirty[i] = 0;
          publish(i);
        }
    }
    /// Part of a tick (rc_ready()): the changed rc of drones below its `upto` out now, in one
    /// sendmmsg, while the loop computes the rest. Their Telemetry is published by the tick's
    /// rc_pass (send_now), after the whole batch, so the batch never waits for it; the hook is
    /// not told (notify() ends a tick).
    void rc_part(std::int64_t now) const noexcept {
      service(now, false, f.rc_ready_.load(std::memory_order_acquire));
      m.batch->flush();
    }
    /// Requests, then (not tick_all: after a notify() or an rc_ready()) the rc mailboxes of
    /// drones below `upto` that changed; ticks the links that got something, or every link
    /// (tick_all, the 20 ms timer; `upto` unused), which looks for a notify() every kRcCheck
    /// drones. Marks them for send_now() to publish.
    void service(std::int64_t now, bool tick_all, std::size_t upto) const noexcept {
      Request r;
      while (f.requests_.pop(r)) {
        if (r.drone < m.links.size()) {
          m.links[r.drone]->request(r.action, r.seq, now);
          if (!tick_all &&
              m.addr[r.drone] != 0) {  // send a queued action now, not at the next timer tick
            m.links[r.drone]->tick(now);
            m.dirty[r.drone] = 1;
          }
        }
      }
      const std::size_t end = tick_all ? m.links.size() : std::min(upto, m.links.size());
      for (std::size_t i = 0; i < end; ++i) {
        // The rc mailboxes are read on the loop's notify() only (the tick_all pass leaves them):
        // a timer pass that ran while the loop was still filling them sent part of a tick's rc
        // early and the rest at notify(), so one tick's batch went out in pieces.
        const std::uint64_t v = tick_all ? m.rc_version[i] : f.slots_[i].rc.version();
        const bool changed = v != m.rc_version[i];
        if (changed) {
          m.rc_version[i] = v;
          const RcCommand rc = f.slots_[i].rc.load();
          if (rc.stream)
            m.links[i]->set_rc(rc);
          else
            m.links[i]->clear_rc();
        }
        if (changed || tick_all) {
          if (m.addr[i] != 0) m.links[i]->tick(now);  // an unresolved drone sends nothing
          m.dirty[i] = 1;  // published by send_now(), after the batch went out
        }
        if (tick_all && i % kRcCheck == kRcCheck - 1) rc_first(now);
      }
    }
    bool linked(std::size_t i) const noexcept {
      return m.addr[i] != 0 && m.links[i]->link_state() == LinkState::ok;
    }
    /// A serial-only drone that is unresolved, or lost while on the ground (it may have moved).
    bool needs_discovery() const noexcept {
      for (std::size_t i = 0; i < m.links.size(); ++i) {
        if (!f.drones_[i].ip.empty()) continue;
        if (m.addr[i] == 0) return true;
        const Link& l = *m.links[i];
        if (l.link_state() == LinkState::lost && l.flight() == FlightStatus::landed) return true;
      }
      return false;
    }
    void start_sweep(std::vector<std::uint32_t> hosts, std::int64_t now) const {
      std::vector<std::uint32_t> swept;
      for (const std::uint32_t h : hosts) {
        bool skip = false;
        for (std::size_t i = 0; i < m.addr.size(); ++i)
          skip = skip || (m.addr[i] == h && linked(i));
        if (!skip) swept.push_back(h);
      }
      SweepParams p;
      p.min_gap_ns = m.link_params.min_command_gap_ns;
      p.reply_timeout_ns = m.link_params.command_timeout_ns;
      m.sweep = std::make_unique<Sweep>(swept, p);
      ++m.sweeps;
      m.sweep->tick(now, *m.sweep_tx);
    }
    /// Requests, the periodic re-sweep, the active sweep's tick and its end. I/O thread.
    void discover(std::int64_t now) const {
      {
        std::lock_guard<std::mutex> lock(f.discover_mu_);
        if (f.rediscover_) m.want_discovery = true;
        f.rediscover_ = false;
        for (auto& s : f.scans_) m.pending_scans.push_back(std::move(s));
        f.scans_.clear();
      }
      if (!m.sweep) {
        if (!m.pending_scans.empty()) {
          m.sweep_is_scan = true;
          m.scan_hosts = std::move(m.pending_scans.front().first);
          m.scan_done = std::move(m.pending_scans.front().second);
          m.pending_scans.erase(m.pending_scans.begin());
          start_sweep(m.scan_hosts, now);
        } else if (m.want_discovery || (now >= m.next_discovery_ns && needs_discovery())) {
          m.want_discovery = false;
          m.sweep_is_scan = false;
          for (std::size_t i = 0; i < m.addr.size(); ++i)
            if (f.drones_[i].ip.empty() && m.addr[i] == 0) m.resolved[i] = Identity::pending;
          start_sweep(m.discovery_hosts, now);
        } else {
          return;
        }
      }
      m.sweep->tick(now, *m.sweep_tx);
      if (!m.sweep->done()) return;
      std::vector<SweptDrone> found = m.sweep->found();
      m.sweep.reset();
      if (m.sweep_is_scan)
        finish_scan(std::move(found));
      else
        finish_discovery(found, now);
    }
    void finish_discovery(const std::vector<SweptDrone>& found, std::int64_t now) const {
      m.next_discovery_ns = now + m.discovery_interval_ns;
      bool moved = false;
      for (std::size_t i = 0; i < m.addr.size(); ++i) {
        const DroneAddress& d = f.drones_[i];
        if (!d.ip.empty() || linked(i)) continue;  // a linked drone was not swept: it stays
        std::uint32_t at = 0;
        int matches = 0;
        for (const SweptDrone& s : found) {
          if (d.serial != s.serial) continue;
          ++matches;
          at = s.address;
        }
        for (std::size_t k = 0; k < m.addr.size() && matches == 1; ++k)
          if (k != i && m.addr[k] == at) matches = 2;  // another drone's address: not this one
        if (matches != 1) {
          m.resolved[i] = matches == 0 ? Identity::unresolved : Identity::duplicate;
          moved = moved || m.addr[i] != 0;
          m.addr[i] = 0;
          continue;
        }
        m.resolved[i] = Identity::unchecked;  // its Link's sn? answer decides from now on
        if (m.addr[i] == at) continue;
        m.addr[i] = at;  // found, or found at a new address (DHCP): a fresh Link there
        m.transports[i]->set_address(at);
        m.links[i] = std::make_unique<Link>(*m.transports[i], m.link_params);
        moved = true;
      }
      if (moved) m.rebuild_by_ip();
    }
    void finish_scan(std::vector<SweptDrone> found) const {
      const std::int64_t now = rt::mono_ns();
      for (std::size_t i = 0; i < m.addr.size(); ++i) {  // the linked drones were not swept
        if (!linked(i) ||
            std::find(m.scan_hosts.begin(), m.scan_hosts.end(), m.addr[i]) == m.scan_hosts.end())
          continue;
        const Link& l = *m.links[i];
        SweptDrone s;
        s.address = m.addr[i];
        std::memcpy(s.serial, l.serial(), std::strlen(l.serial()));
        s.battery = l.battery();
        s.sdk = l.sdk_version();
        s.snr = l.wifi_snr();
        s.reply_ms = l.quality(now).rtt_p50_ms;
        found.push_back(s);
      }
      std::sort(found.begin(), found.end(),
                [](const SweptDrone& a, const SweptDrone& b) { return a.address < b.address; });
      auto done = std::move(m.scan_done);
      m.scan_done = nullptr;
      if (done) done(std::move(found));
    }
    void arm_timer() const {
      m.next_tick += std::chrono::milliseconds(20);
      const auto now = std::chrono::steady_clock::now();
      if (m.next_tick < now) m.next_tick = now;  // fell behind: do not burst
      m.timer.expires_at(m.next_tick);
      m.timer.async_wait([*this](const boost::system::error_code& ec) {
        if (ec) return;
        const std::int64_t now = rt::mono_ns();
        rc_first(now);
        discover(now);
        service(now, true, 0);
        send_now();
        publish_counters();
        arm_timer();
      });
    }
    void arm_wake() const {
      m.wake.async_wait(asio::posix::descriptor_base::wait_read,
                        [*this](const boost::system::error_code& ec) {
                          if (ec) return;
                          std::uint64_t v = 0;
                          if (::read(m.wake.native_handle(), &v, sizeof v) < 0) {
                            // EAGAIN: a spurious wake-up; nothing to drain.
                          }
                          if (f.rc_due_.exchange(false, std::memory_order_acq_rel))
                            rc_pass(rt::mono_ns());  // the tick's rc: one sendmmsg per 1024
                          else
                            rc_part(rt::mono_ns());  // rc_ready(): the part computed so far
                          arm_wake();
                        });
    }
    void arm_recv(bool state) const {
      udp::socket& s = state ? m.state_sock : m.cmd_sock;
      auto& buf = state ? m.state_buf : m.cmd_buf;
      udp::endpoint& from = state ? m.state_from : m.cmd_from;
      s.async_receive_from(asio::buffer(buf), from,
                           [*this, state](const boost::system::error_code& ec, std::size_t n) {
                             if (ec == asio::error::operation_aborted) return;
                             rc_first(rt::mono_ns());
                             if (!ec) on_datagram(state, n);
                             m.batch->flush();  // e.g. the next queued command after an ok
                             arm_recv(state);
                           });
    }
    /// Size first (oversize from anyone), then the source (unknown IP, then, for a reply, not
    /// from ip:drone_port), then empty; only a datagram that passes all reaches the drone's Link.
    void on_datagram(bool state, std::size_t n) const noexcept {
      ++m.rx;
      if (n > kMaxDatagram) {
        ++m.oversize;
        return;
      }
      const udp::endpoint& from = state ? m.state_from : m.cmd_from;
      const int i = m.find(from);
      if (i < 0) {
        const bool to_sweep = !state && m.sweep && from.address().is_v4() &&
                              from.port() == m.drone_port &&
                              m.sweep->on_reply(from.address().to_v4().to_uint(),
                                                {m.cmd_buf.data(), n}, rt::mono_ns());
        if (to_sweep)
          ++m.sweep_replies;
        else
          ++m.dropped_unknown;
        return;
      }
      if (!state && from.port() != m.drone_port) {
        ++m.wrong_port;
        return;
      }
      if (n == 0) {
        ++m.empty;
        return;
      }
      const std::string_view bytes((state ? m.state_buf : m.cmd_buf).data(), n);
      Link& l = *m.links[static_cast<std::size_t>(i)];
      if (state)
        l.on_state(bytes, rt::mono_ns());
      else
        l.on_reply(bytes, rt::mono_ns());
      publish(static_cast<std::size_t>(i));
    }
  };

  const Ops ops{*this, m};
  for (std::size_t i = 0; i < drones_.size(); ++i) ops.publish(i);
  ops.publish_counters();
  m.next_tick = std::chrono::steady_clock::now();
  ops.arm_timer();
  ops.arm_wake();
  ops.arm_recv(false);
  ops.arm_recv(true);
  tid_.clear();
  thread_ = std::thread([this, &m] {
    tid_.publish();
    m.io.run();
  });
  rt::set_thread_name(thread_.native_handle(), "skein-io");
}

int FleetIo::pin_thread(int cpu) noexcept {
  if (!thread_.joinable()) return ESRCH;
  return rt::pin_to_cpu(thread_.native_handle(), cpu);
}

int FleetIo::set_fifo(int priority) noexcept {
  if (!thread_.joinable()) return ESRCH;
  return rt::set_fifo(thread_.native_handle(), priority);
}

int FleetIo::set_nice(int nice) noexcept {
  if (!thread_.joinable()) return ESRCH;
  return rt::set_nice(tid_.wait(), nice);
}

void FleetIo::stop() {
  if (!impl_) return;
  impl_->io.stop();
  if (thread_.joinable()) thread_.join();
  impl_.reset();
}

void FleetIo::set_rc(std::size_t drone, const RcCommand& rc) noexcept {
  if (drone < drones_.size()) slots_[drone].rc.store(rc);
}

bool FleetIo::request(std::size_t drone, Action action, std::uint32_t seq) noexcept {
  if (drone >= drones_.size() || action == Action::none ||
      !requests_.push(Request{static_cast<std::uint32_t>(drone), action, seq})) {
    dropped_requests_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  return true;
}

Telemetry FleetIo::telemetry(std::size_t drone) const noexcept {
  if (drone >= drones_.size()) return Telemetry{};
  return slots_[drone].telemetry.load();
}

void FleetIo::notify(std::int64_t tick_ns) noexcept {
  rc_ready_.store(drones_.size(), std::memory_order_release);
  notified_ns_.store(tick_ns, std::memory_order_release);
  rc_due_.store(true, std::memory_order_release);
  const std::uint64_t one = 1;
  if (::write(event_fd_, &one, sizeof one) < 0) {
    // EAGAIN only if the counter would overflow: the I/O thread is awake anyway.
  }
}

void FleetIo::rc_ready(std::size_t upto) noexcept {
  rc_ready_.store(std::min(upto, drones_.size()), std::memory_order_release);
  const std::uint64_t one = 1;
  if (::write(event_fd_, &one, sizeof one) < 0) {
    // EAGAIN only if the counter would overflow: the I/O thread is awake anyway.
  }
}

std::int64_t FleetIo::rc_sent_tick_ns() const noexcept {
  return rc_sent_ns_.load(std::memory_order_acquire);
}

void FleetIo::set_rc_sent_hook(RcSentHook* hook) noexcept {
  hook_.store(hook);  // seq_cst: the I/O thread either sees it gone or is seen busy
  if (hook != nullptr) return;
  while (hook_busy_.load()) std::this_thread::yield();
}

void FleetIo::rediscover() {
  std::lock_guard<std::mutex> lock(discover_mu_);
  rediscover_ = true;
}

bool FleetIo::scan(std::vector<std::uint32_t> hosts,
                   std::function<void(std::vector<SweptDrone>)> done) {
  if (!impl_) return false;
  std::lock_guard<std::mutex> lock(discover_mu_);
  scans_.emplace_back(std::move(hosts), std::move(done));
  return true;
}

Counters FleetIo::counters() const noexcept {
  return counters_.load();
}

}  // namespace skein::tello
