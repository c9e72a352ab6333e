// FleetIo: the asio thread behind the Tello links (see fleet_io.hpp).
#include "skein/tello/fleet_io.hpp"

#include <sys/eventfd.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <stdexcept>
#include <string>
#include <utility>

// After <utility>: asio 1.74's awaitable.hpp uses std::exchange without including it.
#include <boost/asio.hpp>

#include "skein/rt/clock.hpp"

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

/// Sends one drone's datagrams through the shared command socket. I/O thread only.
class UdpTransport final : public Transport {
 public:
  UdpTransport(udp::socket& sock, udp::endpoint ep, std::uint64_t& errors)
      : sock_(sock), ep_(std::move(ep)), errors_(errors) {}
  void send(std::string_view d) override {
    boost::system::error_code ec;
    sock_.send_to(asio::buffer(d.data(), d.size()), ep_, 0, ec);  // non-blocking socket
    if (ec) ++errors_;
  }

 private:
  udp::socket& sock_;
  udp::endpoint ep_;
  std::uint64_t& errors_;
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
  std::vector<std::unique_ptr<UdpTransport>> transports;
  std::vector<std::unique_ptr<Link>> links;
  std::vector<std::uint64_t> rc_version;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> by_ip;  // (IPv4, drone), sorted
  std::array<char, kMaxDatagram + 1> cmd_buf{}, state_buf{};   // +1: longer ones are seen
  udp::endpoint cmd_from, state_from;
  std::uint64_t wake_value = 0;
  std::uint64_t dropped_unknown = 0, wrong_port = 0, oversize = 0, empty = 0, rx = 0,
                send_errors = 0;
  unsigned short drone_port = 0;
  std::chrono::steady_clock::time_point next_tick;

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
  for (std::size_t i = 0; i < drones_.size(); ++i) slots_[i].telemetry.store(Telemetry{});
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

  const LinkParams lp = LinkParams::from(cfg_);
  for (std::size_t i = 0; i < drones_.size(); ++i) {
    const udp::endpoint ep(asio::ip::make_address_v4(drones_[i].ip),
                           static_cast<unsigned short>(cfg_.drone_port));
    m.transports.push_back(std::make_unique<UdpTransport>(m.cmd_sock, ep, m.send_errors));
    m.links.push_back(std::make_unique<Link>(*m.transports.back(), lp));
    m.rc_version.push_back(slots_[i].rc.version());
    m.by_ip.emplace_back(ep.address().to_v4().to_uint(), static_cast<std::uint32_t>(i));
  }
  std::sort(m.by_ip.begin(), m.by_ip.end());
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
      t.templ_c = s.templ;
      t.temph_c = s.temph;
      t.last_state_ns = l.last_state_ns();
      t.last_reply_ns = l.last_reply_ns();
      t.action = l.action_status();
      t.quality = l.quality(rt::mono_ns());
      const std::string& ip = f.drones_[i].ip;
      std::memcpy(t.address, ip.data(), std::min(ip.size(), sizeof t.address - 1));
      std::memcpy(t.serial, l.serial(), std::strlen(l.serial()));
      t.sdk_version = l.sdk_version();
      t.wifi_snr = l.wifi_snr();
      t.identity = identity_verdict(f.drones_[i].serial, l.serial(), l.identity_done());
      f.slots_[i].telemetry.store(t);
    }
    void publish_counters() const noexcept {
      Counters c;
      c.dropped_unknown_source = m.dropped_unknown;
      c.wrong_port = m.wrong_port;
      c.oversize = m.oversize;
      c.empty = m.empty;
      c.rx = m.rx;
      c.send_errors = m.send_errors;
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
    /// Requests, then rc mailboxes that changed; ticks the links that got something.
    void service(std::int64_t now, bool tick_all) const noexcept {
      Request r;
      while (f.requests_.pop(r)) {
        if (r.drone < m.links.size()) {
          m.links[r.drone]->request(r.action, r.seq, now);
          if (!tick_all) {  // send a queued action now, not at the next timer tick
            m.links[r.drone]->tick(now);
            publish(r.drone);
          }
        }
      }
      for (std::size_t i = 0; i < m.links.size(); ++i) {
        const std::uint64_t v = f.slots_[i].rc.version();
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
          m.links[i]->tick(now);
          publish(i);
        }
      }
    }
    void arm_timer() const {
      m.next_tick += std::chrono::milliseconds(20);
      const auto now = std::chrono::steady_clock::now();
      if (m.next_tick < now) m.next_tick = now;  // fell behind: do not burst
      m.timer.expires_at(m.next_tick);
      m.timer.async_wait([*this](const boost::system::error_code& ec) {
        if (ec) return;
        service(rt::mono_ns(), true);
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
                          service(rt::mono_ns(), false);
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
                             if (!ec) on_datagram(state, n);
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
  thread_ = std::thread([&m] { m.io.run(); });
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

void FleetIo::notify() noexcept {
  const std::uint64_t one = 1;
  if (::write(event_fd_, &one, sizeof one) < 0) {
    // EAGAIN only if the counter would overflow: the I/O thread is awake anyway.
  }
}

Counters FleetIo::counters() const noexcept {
  return counters_.load();
}

}  // namespace skein::tello
