// The send floor (see send_floor.hpp).
#include "skein/bench/send_floor.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <pthread.h>
#include <sched.h>
#include <sys/epoll.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "skein/bench/sniffer.hpp"
#include "skein/bench/stats.hpp"
#include "skein/rt/clock.hpp"
#include "skein/rt/realtime.hpp"
#include "skein/tello/send_batch.hpp"

namespace skein::bench {

using nlohmann::json;

namespace {

/// The same bytes FleetIo sends for a stick command.
constexpr std::string_view kRc = "rc 10 -20 30 -40";

std::uint32_t receiver_ip(int i) {  // 127.3.0.1, 127.3.0.2, ... 250 per /24
  return (127u << 24) | (3u << 16) | (static_cast<std::uint32_t>(i / 250) << 8) |
         static_cast<std::uint32_t>(i % 250 + 1);
}

int bound_socket(std::uint32_t ip, sockaddr_in& out) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (fd < 0) throw std::runtime_error(std::string("socket: ") + std::strerror(errno));
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(ip);
  socklen_t len = sizeof a;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) != 0) {
    const int e = errno;
    ::close(fd);
    throw std::runtime_error(std::string("bind: ") + std::strerror(e));
  }
  out = a;
  return fd;
}

/// The sockets of one run, closed on scope exit.
struct Sockets {
  std::vector<int> fds;
  ~Sockets() {
    for (const int fd : fds) ::close(fd);
  }
};

void drain(const std::vector<int>& fds) {
  char buf[64];
  for (const int fd : fds)
    while (::recv(fd, buf, sizeof buf, MSG_DONTWAIT) > 0) {
    }
}

/// A thousand receivers need more descriptors than the usual soft limit of 1024.
void raise_descriptor_limit() {
  rlimit r{};
  if (::getrlimit(RLIMIT_NOFILE, &r) == 0 && r.rlim_cur < r.rlim_max) {
    r.rlim_cur = r.rlim_max;
    ::setrlimit(RLIMIT_NOFILE, &r);
  }
}

/// The sim's side of a latency row: one thread waiting in epoll on every receiver socket and
/// reading each ready one dry (as skein-sim's asio reactor does), until destroyed.
class EpollReceiver {
 public:
  EpollReceiver(const std::vector<int>& fds, int fifo_priority)
      : ep_(::epoll_create1(EPOLL_CLOEXEC)) {
    if (ep_ < 0) throw std::runtime_error(std::string("epoll_create1: ") + std::strerror(errno));
    for (const int fd : fds) {
      epoll_event e{};
      e.events = EPOLLIN;
      e.data.fd = fd;
      if (::epoll_ctl(ep_, EPOLL_CTL_ADD, fd, &e) != 0) {
        ::close(ep_);
        throw std::runtime_error(std::string("epoll_ctl: ") + std::strerror(errno));
      }
    }
    thread_ = std::thread([this, fifo_priority] {
      if (fifo_priority > 0) fifo_ = rt::set_fifo(::pthread_self(), fifo_priority) == 0;
      run();
    });
  }
  ~EpollReceiver() {
    stop_.store(true);
    thread_.join();
    ::close(ep_);
  }
  EpollReceiver(const EpollReceiver&) = delete;
  EpollReceiver& operator=(const EpollReceiver&) = delete;
  std::uint64_t received() const { return received_.load(std::memory_order_acquire); }
  bool fifo() const { return fifo_.load(); }

 private:
  void run() {
    epoll_event ev[256];
    char buf[64];
    while (!stop_.load(std::memory_order_relaxed)) {
      const int n = ::epoll_wait(ep_, ev, 256, 20);
      for (int k = 0; k < n; ++k)
        while (::recv(ev[k].data.fd, buf, sizeof buf, MSG_DONTWAIT) > 0)
          received_.fetch_add(1, std::memory_order_release);
    }
  }
  int ep_;
  std::atomic<bool> stop_{false}, fifo_{false};
  std::atomic<std::uint64_t> received_{0};
  std::thread thread_;
};

/// Until the receiver has read `want` datagrams, or 50 ms.
void wait_received(const EpollReceiver& r, std::uint64_t want) {
  const std::int64_t until = rt::mono_ns() + 50'000'000;
  while (r.received() < want && rt::mono_ns() < until) {
    const timespec t{0, 100'000};
    ::nanosleep(&t, nullptr);
  }
}

json figures(std::vector<double> v) {
  const double least = v.empty() ? 0 : *std::min_element(v.begin(), v.end());
  json j = stats_json(stats_of(std::move(v)));
  j["min"] = r1(least);
  return j;
}

}  // namespace

json send_floor(int drones, int batches, int fifo_priority, FloorLab lab) {
  if (fifo_priority > 0) {
    json out;
    std::thread t([&] {
      sched_param sp{};
      sp.sched_priority = fifo_priority;
      const bool rt = ::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &sp) == 0;
      out = send_floor(drones, batches, 0, lab);
      out["policy"] = rt ? "fifo" : "other";
    });
    t.join();
    return out;
  }
  try {
    raise_descriptor_limit();
    Sockets s;
    std::vector<sockaddr_in> to(static_cast<std::size_t>(drones));
    for (int i = 0; i < drones; ++i)
      s.fds.push_back(bound_socket(receiver_ip(i), to[static_cast<std::size_t>(i)]));
    const std::vector<int> receivers = s.fds;
    sockaddr_in self{};
    const int tx = bound_socket(receiver_ip(1000), self);  // 127.3.4.1: no receiver's
    s.fds.push_back(tx);
    tello::SendBatch batch(tx, static_cast<std::size_t>(drones), 64);
    Sniffer sniffer;  // declared before the receiver: it stops last
    std::string why;
    if (lab.sniffer && !sniffer.open(why)) throw std::runtime_error("sniffer: " + why);
    std::unique_ptr<EpollReceiver> rx;
    if (lab.receiver) rx = std::make_unique<EpollReceiver>(receivers, lab.receiver_priority);
    std::uint64_t sent = 0;
    auto drained = [&] {  // every datagram of the batch read before the next batch
      sent += static_cast<std::uint64_t>(drones);
      if (rx) {
        wait_received(*rx, sent);
        sent = std::min(sent, rx->received());  // a lost datagram costs one wait, not every later
      } else {
        drain(receivers);
      }
    };
    std::vector<double> one_by_one, batched;
    for (int k = 0; k < batches; ++k) {
      std::int64_t t0 = rt::mono_ns();
      for (const sockaddr_in& a : to)
        ::sendto(tx, kRc.data(), kRc.size(), MSG_DONTWAIT, reinterpret_cast<const sockaddr*>(&a),
                 sizeof a);
      one_by_one.push_back(static_cast<double>(rt::mono_ns() - t0) / 1e3);
      drained();
      t0 = rt::mono_ns();
      for (const sockaddr_in& a : to) batch.add(ntohl(a.sin_addr.s_addr), ntohs(a.sin_port), kRc);
      batch.flush();
      batched.push_back(static_cast<double>(rt::mono_ns() - t0) / 1e3);
      drained();
      const timespec gap{0, 1'000'000};  // a sender that sleeps between ticks, as FleetIo's does
      ::nanosleep(&gap, nullptr);
    }
    json out = {{"drones", drones},
                {"policy", "other"},
                {"batches", batches},
                {"sendto_us", figures(std::move(one_by_one))},
                {"sendmmsg_us", figures(std::move(batched))},
                {"send_errors", batch.stats().errors}};
    if (lab.receiver || lab.sniffer) {
      const std::string policy = !rx ? "none"
                                 : rx->fifo()
                                     ? "epoll, fifo " + std::to_string(lab.receiver_priority)
                                     : "epoll, other";
      out["lab"] = {{"receiver", policy}, {"sniffer", lab.sniffer}};
      if (rx) out["received"] = rx->received();
    }
    return out;
  } catch (const std::exception& e) {
    return {{"drones", drones}, {"error", std::string("send floor: ") + e.what()}};
  }
}

}  // namespace skein::bench
