#include "skein/sim/vrpn_server.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "skein/mocap/vrpn.hpp"

namespace skein::sim {
namespace vrpn = mocap::vrpn;
namespace {
constexpr std::int32_t kPosQuatTypeId = 0;
constexpr std::size_t kMaxQueued = 1 << 20;

std::vector<std::uint8_t> frame(std::int32_t sender, std::int32_t type, std::int32_t sec,
                                std::int32_t usec, std::int32_t seq, const std::uint8_t* body,
                                std::size_t len) {
  std::vector<std::uint8_t> m(vrpn::kHeaderSize + vrpn::padded(len), 0);
  vrpn::write_i32(&m[0], static_cast<std::int32_t>(vrpn::kHeaderSize + len));
  vrpn::write_i32(&m[4], sec);
  vrpn::write_i32(&m[8], usec);
  vrpn::write_i32(&m[12], sender);
  vrpn::write_i32(&m[16], type);
  vrpn::write_i32(&m[20], seq);
  std::memcpy(&m[vrpn::kHeaderSize], body, len);
  return m;
}
}  // namespace

std::vector<std::uint8_t> VrpnServer::encode_description(std::int32_t type, std::int32_t id,
                                                         const std::string& name, std::int32_t sec,
                                                         std::int32_t usec, std::int32_t seq) {
  std::vector<std::uint8_t> body(4 + name.size() + 1, 0);
  vrpn::write_i32(body.data(), static_cast<std::int32_t>(name.size() + 1));
  std::memcpy(body.data() + 4, name.data(), name.size());
  return frame(id, type, sec, usec, seq, body.data(), body.size());
}

std::vector<std::uint8_t> VrpnServer::encode_pos_quat(std::int32_t sender, std::int32_t type,
                                                      const core::Vec3& p, const core::Quat& q,
                                                      std::int32_t sec, std::int32_t usec,
                                                      std::int32_t seq) {
  std::uint8_t body[vrpn::kPosQuatBodySize] = {};
  vrpn::write_i32(body, 0);  // sensor 0; bytes 4..7 padding
  for (int i = 0; i < 3; ++i) vrpn::write_f64(body + 8 + 8 * i, p[i]);
  const double quat[4] = {q.x(), q.y(), q.z(), q.w()};
  for (int i = 0; i < 4; ++i) vrpn::write_f64(body + 32 + 8 * i, quat[i]);
  return frame(sender, type, sec, usec, seq, body, sizeof body);
}

VrpnServer::VrpnServer(const std::string& ip, int port, std::vector<std::string> trackers)
    : trackers_(std::move(trackers)) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  if (inet_pton(AF_INET, ip.c_str(), &a.sin_addr) != 1)
    throw std::runtime_error("vrpn server: '" + ip + "' is not an IPv4 address");
  listen_fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  const int one = 1;
  ::setsockopt(listen_fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  if (listen_fd_ < 0 || ::bind(listen_fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) < 0 ||
      ::listen(listen_fd_, 16) < 0) {
    const std::string why = std::strerror(errno);
    if (listen_fd_ >= 0) ::close(listen_fd_);
    throw std::runtime_error("vrpn server: cannot listen on " + ip + ":" + std::to_string(port) +
                             ": " + why);
  }
}

VrpnServer::~VrpnServer() {
  for (auto& c : clients_) ::close(c.fd);
  if (listen_fd_ >= 0) ::close(listen_fd_);
}

void VrpnServer::queue(Client& c, const std::vector<std::uint8_t>& bytes) {
  if (c.fd < 0) return;
  if (c.out.size() + bytes.size() > kMaxQueued) {  // too slow: drop it
    ::close(c.fd);
    c.fd = -1;
    return;
  }
  c.out.insert(c.out.end(), bytes.begin(), bytes.end());
}

void VrpnServer::flush(Client& c) {
  while (c.fd >= 0 && !c.out.empty()) {
    const ssize_t n = ::send(c.fd, c.out.data(), c.out.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
    if (n > 0) {
      c.out.erase(c.out.begin(), c.out.begin() + n);
    } else if (n < 0 && (errno == EAGAIN || errno == EINTR)) {
      return;
    } else {
      ::close(c.fd);
      c.fd = -1;
    }
  }
}

// After the client's cookie: announce the Pos_Quat type and one sender per tracker.
void VrpnServer::greet(Client& c) {
  queue(c, encode_description(vrpn::kTypeDescription, kPosQuatTypeId,
                              std::string(vrpn::kPosQuatType), 0, 0, seq_++));
  for (std::size_t i = 0; i < trackers_.size(); ++i)
    queue(c, encode_description(vrpn::kSenderDescription, static_cast<std::int32_t>(i),
                                trackers_[i], 0, 0, seq_++));
}

void VrpnServer::poll() {
  while (true) {
    const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (fd < 0) break;
    const int one = 1;
    ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    Client c;
    c.fd = fd;
    const auto cookie = vrpn::make_cookie();
    c.out.assign(cookie.begin(), cookie.end());
    clients_.push_back(std::move(c));
  }
  for (auto& c : clients_) {
    std::uint8_t buf[4096];
    while (c.fd >= 0) {
      const ssize_t n = ::recv(c.fd, buf, sizeof buf, MSG_DONTWAIT);
      if (n > 0) {
        if (!c.cookie_received) {
          c.in.insert(c.in.end(), buf, buf + n);
          if (c.in.size() >= vrpn::kCookieSize) {
            if (!vrpn::check_cookie({c.in.data(), vrpn::kCookieSize}).empty()) {
              ::close(c.fd);  // not a VRPN 07 peer
              c.fd = -1;
              break;
            }
            c.cookie_received = true;
            c.in.clear();
            greet(c);
          }
        }  // later client messages (its own descriptions) are read and ignored
      } else if (n == 0 || (errno != EAGAIN && errno != EINTR)) {
        ::close(c.fd);
        c.fd = -1;
      } else {
        break;
      }
    }
    flush(c);
  }
  std::erase_if(clients_, [](const Client& c) { return c.fd < 0; });
}

void VrpnServer::send_frame(const std::vector<Body>& bodies, std::int64_t capture_wall_ns) {
  const auto sec = static_cast<std::int32_t>(capture_wall_ns / 1'000'000'000);
  const auto usec = static_cast<std::int32_t>((capture_wall_ns % 1'000'000'000) / 1000);
  std::vector<std::uint8_t> all;
  for (const auto& b : bodies) {
    if (b.tracker >= trackers_.size()) continue;
    const auto m = encode_pos_quat(static_cast<std::int32_t>(b.tracker), kPosQuatTypeId,
                                   b.position, b.orientation, sec, usec, seq_++);
    all.insert(all.end(), m.begin(), m.end());
  }
  for (auto& c : clients_)
    if (c.cookie_received) {
      queue(c, all);
      flush(c);
    }
}

std::size_t VrpnServer::client_count() const {
  return static_cast<std::size_t>(std::count_if(clients_.begin(), clients_.end(), [](const Client& c) {
    return c.fd >= 0 && c.cookie_received;
  }));
}

}  // namespace skein::sim
