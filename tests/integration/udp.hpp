// A UDP socket for integration tests that speak to skein-sim as a client would: bound to
// ip:port (0: any), send text or bytes, receive one datagram within a bounded wait. Shared by the
// sim-conformance and firmware suites.
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace skein::itest {

inline sockaddr_in udp_addr(const char* ip, int port) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  inet_pton(AF_INET, ip, &a.sin_addr);
  return a;
}

struct Udp {
  int fd = -1;
  Udp(const char* ip, int port) {
    fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    int one = 1;
    setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    const sockaddr_in a = udp_addr(ip, port);
    REQUIRE(bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) == 0);
  }
  Udp(const Udp&) = delete;
  Udp& operator=(const Udp&) = delete;
  ~Udp() { close(fd); }
  void send(const std::string& s, const char* ip, int port) const {
    const sockaddr_in a = udp_addr(ip, port);
    sendto(fd, s.data(), s.size(), 0, reinterpret_cast<const sockaddr*>(&a), sizeof a);
  }
  void send_bytes(const std::vector<std::uint8_t>& b, const char* ip, int port) const {
    const sockaddr_in a = udp_addr(ip, port);
    sendto(fd, b.data(), b.size(), 0, reinterpret_cast<const sockaddr*>(&a), sizeof a);
  }
  /// One datagram within `timeout_s`, with its source address.
  std::optional<std::string> recv(double timeout_s, std::string* from = nullptr) const {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(timeout_s * 1000)) <= 0) return std::nullopt;
    char buf[65536];
    sockaddr_in src{};
    socklen_t len = sizeof src;
    const ssize_t n = recvfrom(fd, buf, sizeof buf, 0, reinterpret_cast<sockaddr*>(&src), &len);
    if (n < 0) return std::nullopt;
    if (from) {
      char ip[INET_ADDRSTRLEN];
      inet_ntop(AF_INET, &src.sin_addr, ip, sizeof ip);
      *from = ip;
    }
    return std::string(buf, static_cast<std::size_t>(n));
  }
  std::optional<std::string> recv(std::chrono::milliseconds timeout) const {
    return recv(static_cast<double>(timeout.count()) / 1000.0);
  }
  void drain() const {
    while (recv(0.0)) {
    }
  }
};

}  // namespace skein::itest
