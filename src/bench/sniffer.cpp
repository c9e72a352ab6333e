#include "skein/bench/sniffer.hpp"

#include <arpa/inet.h>
#include <linux/if_packet.h>
#include <net/ethernet.h>
#include <net/if.h>
#include <netinet/ip.h>
#include <poll.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "skein/bench/lab.hpp"
#include "skein/rt/realtime.hpp"

namespace skein::bench {

bool Sniffer::open(std::string& why) {
  fd_ = ::socket(AF_PACKET, SOCK_DGRAM, htons(ETH_P_IP));
  if (fd_ < 0) {
    why = std::string("AF_PACKET socket: ") + std::strerror(errno) + " (needs root)";
    return false;
  }
  sockaddr_ll sll{};
  sll.sll_family = AF_PACKET;
  sll.sll_protocol = htons(ETH_P_IP);
  sll.sll_ifindex = static_cast<int>(if_nametoindex("lo"));
  const int on = 1, buf = 8 << 20;
  ::setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on);
  ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUFFORCE, &buf, sizeof buf);
  if (::bind(fd_, reinterpret_cast<sockaddr*>(&sll), sizeof sll) != 0) {
    why = std::string("bind to lo: ") + std::strerror(errno);
    return false;
  }
  inet_pton(AF_INET, kServerIp, &server_);
  frames_.reserve(1 << 16);
  rc_.reserve(1 << 21);
  thread_ = std::thread([this] { run(); });
  rt::set_thread_name(thread_.native_handle(), "bench-sniffer");
  return true;
}

Sniffer::~Sniffer() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
  if (fd_ >= 0) ::close(fd_);
}

void Sniffer::stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

std::uint64_t Sniffer::kernel_drops() const {
  tpacket_stats st{};
  socklen_t len = sizeof st;
  if (::getsockopt(fd_, SOL_PACKET, PACKET_STATISTICS, &st, &len) != 0) return 0;
  return st.tp_drops;
}

void Sniffer::run() {
  std::uint8_t buf[2048];
  char ctrl[256];
  while (!stop_) {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, 100) <= 0) continue;
    for (;;) {
      sockaddr_ll from{};
      iovec iov{buf, sizeof buf};
      msghdr m{};
      m.msg_name = &from;
      m.msg_namelen = sizeof from;
      m.msg_iov = &iov;
      m.msg_iovlen = 1;
      m.msg_control = ctrl;
      m.msg_controllen = sizeof ctrl;
      const ssize_t n = ::recvmsg(fd_, &m, MSG_DONTWAIT);
      if (n <= 0) break;
      if (from.sll_pkttype != PACKET_HOST) continue;  // lo shows each packet twice
      if (!recording_.load(std::memory_order_acquire)) continue;
      std::int64_t t = 0;
      for (cmsghdr* c = CMSG_FIRSTHDR(&m); c; c = CMSG_NXTHDR(&m, c))
        if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
          timespec ts;
          std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
          t = static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
        }
      if (t == 0) continue;
      classify(buf, static_cast<std::size_t>(n), t);
    }
  }
}

void Sniffer::classify(const std::uint8_t* b, std::size_t n, std::int64_t t) {
  if (n < 20 || (b[0] >> 4) != 4 || b[9] != IPPROTO_UDP) return;
  const std::size_t ihl = static_cast<std::size_t>(b[0] & 0x0f) * 4;
  if (n < ihl + 8 + 3) return;
  in_addr src, dst;
  std::memcpy(&src, b + 12, 4);
  std::memcpy(&dst, b + 16, 4);
  const std::uint8_t* u = b + ihl;
  const int dport = (u[2] << 8) | u[3];
  const std::uint8_t* pay = u + 8;
  const std::size_t plen = n - ihl - 8;
  if (src.s_addr == server_.s_addr && plen >= 2 && pay[0] == 7 && pay[1] == 0) {
    if (frames_.size() < frames_.capacity()) frames_.push_back(t);  // NAT_FRAMEOFDATA
  } else if (dport == kDronePort && std::memcmp(pay, "rc ", 3) == 0) {
    const int last = static_cast<int>(ntohl(dst.s_addr) & 0xff);
    if (rc_.size() < rc_.capacity()) rc_.push_back({t, last - 11});
  }
}

}  // namespace skein::bench
