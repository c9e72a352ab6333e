#include "skein/sim/vrpn_server.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <ctime>
#include <stdexcept>

#include "skein/mocap/vrpn.hpp"
#include "skein/rt/clock.hpp"

namespace skein::sim {
namespace vrpn = mocap::vrpn;
namespace {
// The server's type ids, announced in its type descriptions.
constexpr std::int32_t kPosQuatTypeId = 0;
constexpr std::int32_t kPingTypeId = 1;
constexpr std::int32_t kPongTypeId = 2;
constexpr std::size_t kMaxQueued = 1 << 20;
// The library marshals UDP messages into a buffer of vrpn_CONNECTION_UDP_BUFLEN = 1472 bytes
// (MTU 1500 - IP/UDP headers, vrpn_Connection.h) and sends it whenever the next would not fit.
constexpr std::size_t kUdpDatagram = 1472;

sockaddr_in address(const std::string& ip, int port) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  if (inet_pton(AF_INET, ip.c_str(), &a.sin_addr) != 1)
    throw std::runtime_error("vrpn server: '" + ip + "' is not an IPv4 address");
  return a;
}

void now_wall(std::int32_t& sec, std::int32_t& usec) {
  const std::int64_t ns = rt::clock_ns(CLOCK_REALTIME);
  sec = static_cast<std::int32_t>(ns / 1'000'000'000);
  usec = static_cast<std::int32_t>(ns % 1'000'000'000 / 1000);
}

void close_fd(int& fd) {
  if (fd >= 0) ::close(fd);
  fd = -1;
}
}  // namespace

std::vector<std::uint8_t> VrpnServer::encode_description(std::int32_t type, std::int32_t id,
                                                         const std::string& name, std::int32_t sec,
                                                         std::int32_t usec, std::int32_t seq) {
  return vrpn::encode_description(type, id, name, sec, usec, seq);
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
  return vrpn::encode_message(sender, type, sec, usec, seq, body);
}

VrpnServer::VrpnServer(const std::string& ip, int port, std::vector<std::string> trackers,
                       VrpnServerOptions options)
    : ip_(ip), trackers_(std::move(trackers)), options_(options) {
  const sockaddr_in a = address(ip, port);
  const auto fail = [&](const char* what) {
    const std::string why = std::strerror(errno);
    close_fd(listen_fd_);
    close_fd(udp_fd_);
    throw std::runtime_error(std::string("vrpn server: cannot ") + what + " " + ip + ":" +
                             std::to_string(port) + ": " + why);
  };
  listen_fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  const int one = 1;
  if (listen_fd_ < 0) fail("open a TCP socket for");
  ::setsockopt(listen_fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  if (::bind(listen_fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) < 0 ||
      ::listen(listen_fd_, 16) < 0)
    fail("listen on TCP");
  udp_fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (udp_fd_ < 0 || ::bind(udp_fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) < 0)
    fail("bind UDP (connection requests)");
}

VrpnServer::~VrpnServer() {
  for (auto& c : clients_) close_client(c);
  close_fd(listen_fd_);
  close_fd(udp_fd_);
}

void VrpnServer::close_client(Client& c) {
  close_fd(c.fd);
  close_fd(c.udp_in);
  close_fd(c.udp_out);
}

void VrpnServer::queue(Client& c, const std::vector<std::uint8_t>& bytes) {
  if (c.fd < 0) return;
  if (c.out.size() + bytes.size() > kMaxQueued) {  // too slow: drop it
    close_client(c);
    return;
  }
  c.out.insert(c.out.end(), bytes.begin(), bytes.end());
}

void VrpnServer::flush(Client& c) {
  while (c.fd >= 0 && !c.connecting && !c.out.empty()) {
    const ssize_t n = ::send(c.fd, c.out.data(), c.out.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
    if (n > 0) {
      c.out.erase(c.out.begin(), c.out.begin() + n);
    } else if (n < 0 && (errno == EAGAIN || errno == EINTR)) {
      return;
    } else {
      close_client(c);
    }
  }
}

// After the client's cookie, in the library's order (finish_new_connection_setup): the UDP
// description (call-back connections only: a TCP-accepted one is TCP-only), the senders, the types.
void VrpnServer::greet(Client& c) {
  std::int32_t sec = 0, usec = 0;
  now_wall(sec, usec);
  if (c.callback) {
    c.udp_in = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    sockaddr_in a = address(ip_, 0);
    socklen_t len = sizeof a;
    if (c.udp_in < 0 || ::bind(c.udp_in, reinterpret_cast<sockaddr*>(&a), sizeof a) < 0 ||
        ::getsockname(c.udp_in, reinterpret_cast<sockaddr*>(&a), &len) < 0) {
      close_client(c);
      return;
    }
    queue(c, vrpn::encode_udp_description(ip_, ntohs(a.sin_port), sec, usec, c.tcp_seq++));
  }
  for (std::size_t i = 0; i < trackers_.size(); ++i)
    queue(c, vrpn::encode_description(vrpn::kSenderDescription, static_cast<std::int32_t>(i),
                                      trackers_[i], sec, usec, c.tcp_seq++));
  const std::pair<std::int32_t, std::string_view> types[] = {{kPosQuatTypeId, vrpn::kPosQuatType},
                                                             {kPingTypeId, vrpn::kPingType},
                                                             {kPongTypeId, vrpn::kPongType}};
  for (const auto& [id, name] : types)
    queue(c, vrpn::encode_description(vrpn::kTypeDescription, id, std::string(name), sec, usec,
                                      c.tcp_seq++));
}

// Connection requests on the UDP port: validate as the library does, call back (non-blocking).
void VrpnServer::serve_requests() {
  std::uint8_t buf[512];
  while (true) {
    const ssize_t n = ::recv(udp_fd_, buf, sizeof buf, MSG_DONTWAIT);
    if (n < 0) return;
    std::string host, err;
    int port = 0;
    if (!vrpn::parse_udp_request({buf, static_cast<std::size_t>(n)}, host, port, err)) {
      ++counters_.bad_requests;
      counters_.last_error = err;
      continue;
    }
    // The client repeats its request every 2 s until called back; the library flushes the
    // queued requests after serving one. Here: one connection per requesting host:port.
    const std::string peer = host + " " + std::to_string(port);
    if (std::any_of(clients_.begin(), clients_.end(),
                    [&](const Client& c) { return c.fd >= 0 && c.peer == peer; }))
      continue;
    ++counters_.udp_requests;
    Client c;
    c.fd = ::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (c.fd < 0) {
      ++counters_.callback_failures;
      continue;
    }
    const int one = 1;
    ::setsockopt(c.fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    const sockaddr_in to = address(host, port);
    const int r = ::connect(c.fd, reinterpret_cast<const sockaddr*>(&to), sizeof to);
    if (r < 0 && errno != EINPROGRESS) {
      ++counters_.callback_failures;
      counters_.last_error = "call-back to " + peer + ": " + std::strerror(errno);
      ::close(c.fd);
      continue;
    }
    c.connecting = r < 0;
    c.callback = true;
    c.peer = peer;
    const auto cookie = vrpn::make_cookie();
    c.out.assign(cookie.begin(), cookie.end());
    clients_.push_back(std::move(c));
  }
}

void VrpnServer::handle(Client& c, std::int32_t type, std::int32_t sender, const std::uint8_t* body,
                        std::size_t len) {
  std::string_view name, err;
  if (type == vrpn::kSenderDescription || type == vrpn::kTypeDescription) {
    if (!vrpn::parse_description({body, len}, name, err)) return;
    if (type == vrpn::kSenderDescription)
      c.senders[sender] = std::string(name);
    else if (name == vrpn::kPingType)
      c.ping_type = sender;
    return;
  }
  if (type == vrpn::kUdpDescription) {
    // A TCP-only connection ignores it (connect_udp_to does nothing when d_tcp_only).
    if (!c.callback || c.udp_out >= 0 || sender <= 0 || sender > 65535) return;
    std::string_view host;
    if (!vrpn::parse_udp_description({body, len}, host, err)) return;
    sockaddr_in to{};
    try {
      to = address(std::string(host), sender);
    } catch (const std::runtime_error&) {
      return;  // a host name: the sim resolves none; poses stay on TCP
    }
    c.udp_out = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (c.udp_out >= 0 && ::connect(c.udp_out, reinterpret_cast<sockaddr*>(&to), sizeof to) < 0)
      close_fd(c.udp_out);
    return;
  }
  if (type != c.ping_type || type < 0) return;  // other client messages: read and ignored
  ++counters_.pings;
  if (!options_.answer_pings) return;
  // handle_ping is registered per served device: a ping from a name we do not serve is unanswered.
  const auto s = c.senders.find(sender);
  if (s == c.senders.end()) return;
  const auto t = std::find(trackers_.begin(), trackers_.end(), s->second);
  if (t == trackers_.end()) return;
  std::int32_t sec = 0, usec = 0;
  now_wall(sec, usec);
  queue(c, vrpn::encode_message(static_cast<std::int32_t>(t - trackers_.begin()), kPongTypeId, sec,
                                usec, c.tcp_seq++, {}));
  ++counters_.pongs;
}

bool VrpnServer::consume(Client& c, std::vector<std::uint8_t>& bytes) {
  std::size_t off = 0;
  if (!c.cookie_received) {
    if (bytes.size() < vrpn::kCookieSize) return true;
    const std::string why = vrpn::check_cookie({bytes.data(), vrpn::kCookieSize});
    if (!why.empty()) {
      counters_.last_error = why;
      return false;  // not a VRPN 07 peer
    }
    c.cookie_received = true;
    off = vrpn::kCookieSize;
    greet(c);
    if (c.fd < 0) return false;
  }
  while (true) {
    vrpn::Message m;
    std::string_view err;
    const auto st = vrpn::parse_message({bytes.data() + off, bytes.size() - off}, m, err);
    if (st == vrpn::Parse::need_more) break;
    if (st == vrpn::Parse::error) {
      ++counters_.malformed;
      counters_.last_error = std::string(err);
      return false;
    }
    handle(c, m.header.type, m.header.sender, m.body.data(), m.body.size());
    off += m.consumed;
  }
  bytes.erase(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(off));
  return true;
}

void VrpnServer::read_client(Client& c) {
  if (c.connecting) {
    pollfd p{c.fd, POLLOUT, 0};
    if (::poll(&p, 1, 0) != 1) return;
    int err = 0;
    socklen_t len = sizeof err;
    if (::getsockopt(c.fd, SOL_SOCKET, SO_ERROR, &err, &len) < 0 || err != 0) {
      ++counters_.callback_failures;
      counters_.last_error = "call-back to " + c.peer + ": " + std::strerror(err);
      close_client(c);
      return;
    }
    c.connecting = false;
  }
  std::uint8_t buf[4096];
  while (c.fd >= 0) {
    const ssize_t n = ::recv(c.fd, buf, sizeof buf, MSG_DONTWAIT);
    if (n > 0) {
      c.in.insert(c.in.end(), buf, buf + n);
      if (!consume(c, c.in)) close_client(c);
    } else if (n == 0 || (errno != EAGAIN && errno != EINTR)) {
      close_client(c);
    } else {
      break;
    }
  }
}

// Datagrams on the UDP port we announced: whole messages, framed as on TCP.
void VrpnServer::read_udp(Client& c) {
  if (c.udp_in < 0) return;
  std::uint8_t d[4096];  // the library's datagrams are at most 1472 bytes
  while (c.fd >= 0) {
    const ssize_t n = ::recv(c.udp_in, d, sizeof d, MSG_DONTWAIT);
    if (n <= 0) return;
    std::size_t off = 0;
    while (off < static_cast<std::size_t>(n)) {
      vrpn::Message m;
      std::string_view err;
      if (vrpn::parse_message({d + off, static_cast<std::size_t>(n) - off}, m, err) !=
          vrpn::Parse::ok)
        break;  // a torn datagram: the rest of it is dropped
      handle(c, m.header.type, m.header.sender, m.body.data(), m.body.size());
      off += m.consumed;
    }
  }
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
  serve_requests();
  for (auto& c : clients_) {
    read_client(c);
    if (c.cookie_received) read_udp(c);
    flush(c);
  }
  std::erase_if(clients_, [](const Client& c) { return c.fd < 0; });
}

void VrpnServer::send_frame(const std::vector<Body>& bodies, std::int64_t capture_wall_ns) {
  const auto sec = static_cast<std::int32_t>(capture_wall_ns / 1'000'000'000);
  const auto usec = static_cast<std::int32_t>((capture_wall_ns % 1'000'000'000) / 1000);
  for (auto& c : clients_) {
    if (c.fd < 0 || !c.cookie_received) continue;
    const bool udp = c.udp_out >= 0;
    std::vector<std::uint8_t> all;
    const auto send_datagram = [&] {
      if (!all.empty()) ::send(c.udp_out, all.data(), all.size(), MSG_DONTWAIT);  // lossy
      all.clear();
    };
    for (const auto& b : bodies) {
      if (b.tracker >= trackers_.size()) continue;
      const auto m =
          encode_pos_quat(static_cast<std::int32_t>(b.tracker), kPosQuatTypeId, b.position,
                          b.orientation, sec, usec, udp ? c.udp_seq++ : c.tcp_seq++);
      if (udp && all.size() + m.size() > kUdpDatagram) send_datagram();
      all.insert(all.end(), m.begin(), m.end());
    }
    if (udp) {
      send_datagram();
    } else {
      queue(c, all);
      flush(c);
    }
  }
}

std::size_t VrpnServer::client_count() const {
  return static_cast<std::size_t>(
      std::count_if(clients_.begin(), clients_.end(),
                    [](const Client& c) { return c.fd >= 0 && c.cookie_received; }));
}

std::size_t VrpnServer::udp_client_count() const {
  return static_cast<std::size_t>(
      std::count_if(clients_.begin(), clients_.end(),
                    [](const Client& c) { return c.fd >= 0 && c.udp_out >= 0; }));
}

}  // namespace skein::sim
