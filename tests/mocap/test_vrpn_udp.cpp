// VRPN as the library's clients connect (facts: skein/mocap/vrpn.hpp, from vrpn_Connection.C and
// vrpn_BaseClass.C): the UDP connection request and its call-back, poses over UDP after the
// client's UDP_DESCRIPTION, pings and pongs both ways. The test plays the library's client (or
// server) with raw sockets; its bytes are built from the facts, the server's and client's checked
// from the wire. Addresses 127.0.44.x, ports 3088x: used by no other test.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <catch2/catch.hpp>

#include <chrono>
#include <cstring>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "skein/mocap/vrpn.hpp"
#include "skein/mocap/vrpn_client.hpp"
#include "skein/sim/vrpn_server.hpp"

using namespace skein;
namespace vrpn = skein::mocap::vrpn;
using Bytes = std::vector<std::uint8_t>;

namespace {

sockaddr_in addr(const char* ip, int port) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  inet_pton(AF_INET, ip, &a.sin_addr);
  return a;
}

int bound(int type, const char* ip, int port) {
  const int fd = ::socket(AF_INET, type | SOCK_CLOEXEC, 0);
  const int one = 1;
  ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  const sockaddr_in a = addr(ip, port);
  REQUIRE(::bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) == 0);
  return fd;
}

int port_of(int fd) {
  sockaddr_in a{};
  socklen_t len = sizeof a;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  return ntohs(a.sin_port);
}

bool readable(int fd, int ms) {
  pollfd p{fd, POLLIN, 0};
  return ::poll(&p, 1, ms) == 1;
}

std::int64_t wall_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

void send_bytes(int fd, const Bytes& b) {
  REQUIRE(::send(fd, b.data(), b.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(b.size()));
}

Bytes cookie() {
  const auto c = vrpn::make_cookie();
  return Bytes(c.begin(), c.end());
}

struct Msg {
  vrpn::Header h;
  Bytes body;
};

// The library's peer on one TCP stream: reads the cookie, then frames messages.
struct Peer {
  int fd = -1;
  Bytes in;
  bool cookie = false;
  std::vector<Msg> got;
  ~Peer() {
    if (fd >= 0) ::close(fd);
  }
  void read_some(int ms) {
    if (!readable(fd, ms)) return;
    std::uint8_t buf[8192];
    const ssize_t n = ::recv(fd, buf, sizeof buf, MSG_DONTWAIT);
    if (n <= 0) return;
    in.insert(in.end(), buf, buf + n);
    std::size_t off = 0;
    if (!cookie && in.size() >= vrpn::kCookieSize) {
      REQUIRE(vrpn::check_cookie({in.data(), vrpn::kCookieSize}).empty());
      cookie = true;
      off = vrpn::kCookieSize;
    }
    if (!cookie) return;
    while (true) {
      vrpn::Message m;
      std::string_view err;
      const auto st = vrpn::parse_message({in.data() + off, in.size() - off}, m, err);
      REQUIRE(st != vrpn::Parse::error);
      if (st == vrpn::Parse::need_more) break;
      got.push_back({m.header, Bytes(m.body.begin(), m.body.end())});
      off += m.consumed;
    }
    in.erase(in.begin(), in.begin() + static_cast<std::ptrdiff_t>(off));
  }
  // The id a description of `kind` gives `name`, or INT32_MIN.
  std::int32_t id_of(std::int32_t kind, std::string_view name) const {
    for (const auto& m : got) {
      std::string_view n, err;
      if (m.h.type == kind && vrpn::parse_description(m.body, n, err) && n == name)
        return m.h.sender;
    }
    return INT32_MIN;
  }
};

// Polls the server (and `also`) until `done` or ~5 s.
bool pump(
    sim::VrpnServer& srv, const std::function<bool()>& done,
    const std::function<void()>& also = [] {}) {
  for (int i = 0; i < 500; ++i) {
    srv.poll();
    also();
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

}  // namespace

TEST_CASE("vrpn connection request: the library's format, validated as its server does") {
  std::string host, err;
  int port = 0;
  const Bytes req = vrpn::encode_udp_request("10.0.0.5", 40123);
  const std::string want = "10.0.0.5 40123";
  CHECK(req == Bytes(want.c_str(), want.c_str() + want.size() + 1));  // with the NUL
  REQUIRE(vrpn::parse_udp_request(req, host, port, err));
  CHECK(host == "10.0.0.5");
  CHECK(port == 40123);
  const auto text = [](const std::string& s) { return Bytes(s.begin(), s.end()); };
  CHECK(vrpn::parse_udp_request(text("  127.0.0.9\t5000 trailing"), host, port, err));
  CHECK(port == 5000);
  CHECK_FALSE(vrpn::parse_udp_request(text("127.0.0.9 1023"), host, port, err));
  CHECK_THAT(err, Catch::Contains("1023"));
  CHECK_FALSE(vrpn::parse_udp_request(text("127.0.0.9"), host, port, err));
  CHECK_THAT(err, Catch::Contains("malformed"));
  CHECK_FALSE(vrpn::parse_udp_request(text("127.0.0.9 -5000"), host, port, err));
  CHECK_FALSE(vrpn::parse_udp_request(text("evil;host 5000"), host, port, err));
  CHECK_THAT(err, Catch::Contains("letters, digits and dots"));
  CHECK_FALSE(vrpn::parse_udp_request(text("mocaphost 5000"), host, port, err));
  CHECK_THAT(err, Catch::Contains("not an IPv4 address"));
  CHECK_FALSE(vrpn::parse_udp_request(Bytes{}, host, port, err));
  CHECK_FALSE(vrpn::parse_udp_request(Bytes(300, '1'), host, port, err));
  Bytes nul_first = req;
  nul_first[0] = 0;
  CHECK_FALSE(vrpn::parse_udp_request(nul_first, host, port, err));
}

TEST_CASE("vrpn UDP description: hand-written bytes, sender = port, body = the host and its NUL") {
  const Bytes want = {
      0x00, 0x00, 0x00, 0x21,                          // length = 24 + 9 (the unpadded body)
      0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x02,  // sec 1, usec 2
      0x00, 0x00, 0x9C, 0x40,                          // sender = port 40000
      0xFF, 0xFF, 0xFF, 0xFD,                          // type = -3
      0x00, 0x00, 0x00, 0x04,                          // sequence
      '1',  '0',  '.',  '1',  '.',  '2',  '.',  '3',
      0,    0,    0,    0,    0,    0,    0,    0,  // "10.1.2.3\0", pad to 16
  };
  CHECK(vrpn::encode_udp_description("10.1.2.3", 40000, 1, 2, 4) == want);
  vrpn::Message m;
  std::string_view err, host;
  REQUIRE(vrpn::parse_message(want, m, err) == vrpn::Parse::ok);
  REQUIRE(vrpn::parse_udp_description(m.body, host, err));
  CHECK(host == "10.1.2.3");
  CHECK(m.header.sender == 40000);
  CHECK_FALSE(vrpn::parse_udp_description(Bytes{'1', '0'}, host, err));
  CHECK_FALSE(vrpn::parse_udp_description(Bytes{0}, host, err));
}

TEST_CASE("vrpn server: a UDP connection request is called back, poses on TCP, then on UDP") {
  sim::VrpnServer srv("127.0.44.2", 30884, {"uav1", "uav2"});
  const int listener = bound(SOCK_STREAM, "127.0.44.1", 0);
  REQUIRE(::listen(listener, 1) == 0);
  const int lob = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  const sockaddr_in to = addr("127.0.44.2", 30884);
  // A malformed request first: ignored, counted.
  const std::string junk = "127.0.44.1 80";
  ::sendto(lob, junk.c_str(), junk.size() + 1, 0, reinterpret_cast<const sockaddr*>(&to),
           sizeof to);
  const Bytes req = vrpn::encode_udp_request("127.0.44.1", port_of(listener));
  ::sendto(lob, req.data(), req.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to);
  ::sendto(lob, req.data(), req.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to);
  REQUIRE(pump(srv, [&] { return readable(listener, 0); }));
  CHECK(srv.counters().bad_requests == 1);
  CHECK_THAT(srv.counters().last_error, Catch::Contains("80"));
  Peer peer;
  peer.fd = ::accept4(listener, nullptr, nullptr, SOCK_CLOEXEC);
  REQUIRE(peer.fd >= 0);
  // The server writes its cookie first and nothing more before it has ours.
  REQUIRE(pump(srv, [&] {
    peer.read_some(0);
    return peer.cookie;
  }));
  CHECK(peer.got.empty());
  CHECK(peer.in.empty());
  send_bytes(peer.fd, cookie());
  REQUIRE(pump(srv, [&] {
    peer.read_some(0);
    return peer.id_of(vrpn::kTypeDescription, vrpn::kPongType) != INT32_MIN;
  }));
  // The UDP description comes first, then senders, then types.
  REQUIRE(!peer.got.empty());
  CHECK(peer.got[0].h.type == vrpn::kUdpDescription);
  std::string_view host, err;
  REQUIRE(vrpn::parse_udp_description(peer.got[0].body, host, err));
  CHECK(host == "127.0.44.2");
  CHECK(peer.got[0].h.sender > 0);
  const std::int32_t uav2 = peer.id_of(vrpn::kSenderDescription, "uav2");
  const std::int32_t pq = peer.id_of(vrpn::kTypeDescription, vrpn::kPosQuatType);
  REQUIRE(uav2 != INT32_MIN);
  REQUIRE(pq != INT32_MIN);
  CHECK(srv.counters().udp_requests == 1);  // the repeated request made no second call-back
  CHECK(srv.client_count() == 1);

  // Until the client names a UDP port, poses come on TCP.
  const std::vector<sim::VrpnServer::Body> bodies = {
      {1, core::Vec3(1.5, -0.25, 0.75), core::Quat::Identity()}};
  const auto tcp_pose = [&] {
    for (const auto& m : peer.got)
      if (m.h.type == pq && m.h.sender == uav2) return true;
    return false;
  };
  REQUIRE(pump(
      srv,
      [&] {
        peer.read_some(0);
        return tcp_pose();
      },
      [&] { srv.send_frame(bodies, wall_ns()); }));
  CHECK(srv.udp_client_count() == 0);

  // The client's UDP description (as its endpoint packs it): poses move to UDP.
  const int udp_in = bound(SOCK_DGRAM, "127.0.44.1", 0);
  send_bytes(peer.fd, vrpn::encode_udp_description("127.0.44.1", port_of(udp_in), 0, 0, 0));
  REQUIRE(pump(srv, [&] { return srv.udp_client_count() == 1; }));
  std::vector<vrpn::PosQuat> poses;
  REQUIRE(pump(
      srv,
      [&] {
        while (readable(udp_in, 0)) {
          std::uint8_t d[2048];
          const ssize_t n = ::recv(udp_in, d, sizeof d, 0);
          std::size_t off = 0;
          while (n > 0 && off < static_cast<std::size_t>(n)) {
            vrpn::Message m;
            std::string_view e;
            REQUIRE(vrpn::parse_message({d + off, static_cast<std::size_t>(n) - off}, m, e) ==
                    vrpn::Parse::ok);
            off += m.consumed;
            vrpn::PosQuat p;
            if (m.header.type == pq && m.header.sender == uav2 &&
                vrpn::parse_pos_quat(m.body, p, e))
              poses.push_back(p);
          }
        }
        return poses.size() >= 3;
      },
      [&] { srv.send_frame(bodies, wall_ns()); }));
  CHECK(poses[0].pos[0] == 1.5);
  CHECK(poses[0].pos[1] == -0.25);
  CHECK(poses[0].pos[2] == 0.75);
  CHECK(poses[0].quat[3] == 1.0);
  ::close(udp_in);
  ::close(lob);
  ::close(listener);
}

TEST_CASE("vrpn server: a TCP-only client gets no UDP description, pings get pongs") {
  for (const bool answer : {true, false}) {
    sim::VrpnServer srv("127.0.44.3", 30885, {"uav1", "uav2"}, {answer});
    Peer peer;
    peer.fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    const sockaddr_in to = addr("127.0.44.3", 30885);
    REQUIRE(::connect(peer.fd, reinterpret_cast<const sockaddr*>(&to), sizeof to) == 0);
    send_bytes(peer.fd, cookie());
    REQUIRE(pump(srv, [&] {
      peer.read_some(0);
      return peer.id_of(vrpn::kTypeDescription, vrpn::kPongType) != INT32_MIN;
    }));
    for (const auto& m : peer.got) CHECK(m.h.type != vrpn::kUdpDescription);
    const std::int32_t pong = peer.id_of(vrpn::kTypeDescription, vrpn::kPongType);
    const std::int32_t uav2 = peer.id_of(vrpn::kSenderDescription, "uav2");
    // Our ids (the client's own numbering): sender 5 = "uav2", 6 = "nobody", type 3 = ping.
    Bytes out = vrpn::encode_description(vrpn::kSenderDescription, 5, "uav2", 0, 0, 0);
    for (const auto& m : {vrpn::encode_description(vrpn::kSenderDescription, 6, "nobody", 0, 0, 1),
                          vrpn::encode_description(vrpn::kTypeDescription, 3,
                                                   std::string(vrpn::kPingType), 0, 0, 2),
                          vrpn::encode_message(6, 3, 0, 0, 3, {}),  // a name it does not serve
                          vrpn::encode_message(5, 3, 0, 0, 4, {})})
      out.insert(out.end(), m.begin(), m.end());
    send_bytes(peer.fd, out);
    REQUIRE(pump(srv, [&] { return srv.counters().pings == 2; }));
    peer.read_some(200);
    int pongs = 0;
    for (const auto& m : peer.got)
      if (m.h.type == pong) {
        ++pongs;
        CHECK(m.h.sender == uav2);  // from the tracker pinged
        CHECK(m.body.empty());
      }
    CHECK(pongs == (answer ? 1 : 0));
    CHECK(srv.counters().pongs == (answer ? 1u : 0u));
  }
}

namespace {
mocap::SourceOptions client_cfg(const char* server, int port) {
  mocap::SourceOptions c;
  c.protocol = mocap::Protocol::vrpn;
  c.server_ip = server;
  c.vrpn_port = port;
  c.local_ip = "127.0.44.1";
  return c;
}
}  // namespace

TEST_CASE(
    "vrpn client: pings the sim server, times the pongs, notices a server that stops answering") {
  for (const bool answer : {true, false}) {
    sim::VrpnServer srv("127.0.44.4", 30886, {"uav1"}, {answer});
    mocap::PoseBuffer buf(1);
    auto src = mocap::make_vrpn_source(client_cfg("127.0.44.4", 30886), {{"uav1", -1, 0}}, buf);
    src->start();
    const std::vector<sim::VrpnServer::Body> bodies = {
        {0, core::Vec3(0.1, 0.2, 0.3), core::Quat::Identity()}};
    const auto frames = [&] { srv.send_frame(bodies, wall_ns()); };
    if (answer) {
      REQUIRE(pump(
          srv, [&] { return src->stats().pongs >= 2; }, frames));
      const auto st = src->stats();
      CHECK(st.connected);
      CHECK(st.pings >= st.pongs);
      CHECK(st.ping_rtt_ms > 0.0);
      CHECK(st.ping_rtt_ms < 1000.0);
      CHECK(st.ping_rtt_max_ms >= st.ping_rtt_ms);
      CHECK_FALSE(st.pong_overdue);
      CHECK(srv.counters().pongs >= 2);
    } else {
      // The library's client warns after 3 s without a pong; poses keep coming meanwhile.
      REQUIRE(pump(
          srv, [&] { return src->stats().pong_overdue; }, frames));
      const auto st = src->stats();
      CHECK(st.pongs == 0);
      CHECK(st.pings >= 3);
      CHECK(st.connected);
      CHECK(buf.read(0).valid);
      CHECK(buf.read(0).x == Approx(0.1));
    }
    src->stop();
  }
}

TEST_CASE("vrpn client: describes itself after the cookies and answers a server's ping") {
  const int listener = bound(SOCK_STREAM, "127.0.44.5", 30887);
  REQUIRE(::listen(listener, 1) == 0);
  mocap::PoseBuffer buf(1);
  auto src = mocap::make_vrpn_source(client_cfg("127.0.44.5", 30887), {{"uav1", -1, 0}}, buf);
  src->start();
  REQUIRE(readable(listener, 5000));
  Peer peer;
  peer.fd = ::accept4(listener, nullptr, nullptr, SOCK_CLOEXEC);
  REQUIRE(peer.fd >= 0);
  // Nothing but the cookie before ours.
  for (int i = 0; i < 20 && !peer.cookie; ++i) peer.read_some(50);
  REQUIRE(peer.cookie);
  peer.read_some(200);
  CHECK(peer.got.empty());
  Bytes out = cookie();
  for (const auto& m :
       {vrpn::encode_description(vrpn::kSenderDescription, 9, "uav1", 0, 0, 0),
        vrpn::encode_description(vrpn::kTypeDescription, 7, std::string(vrpn::kPingType), 0, 0, 1),
        vrpn::encode_message(9, 7, 0, 0, 2, {})})
    out.insert(out.end(), m.begin(), m.end());
  send_bytes(peer.fd, out);
  std::int32_t pong = INT32_MIN, me = INT32_MIN, ping = INT32_MIN;
  bool ponged = false, pinged = false;
  for (int i = 0; i < 100 && !(ponged && pinged); ++i) {
    peer.read_some(50);
    pong = peer.id_of(vrpn::kTypeDescription, vrpn::kPongType);
    ping = peer.id_of(vrpn::kTypeDescription, vrpn::kPingType);
    me = peer.id_of(vrpn::kSenderDescription, "uav1");
    for (const auto& m : peer.got) {
      if (m.h.type == pong && m.h.sender == me && pong != INT32_MIN) ponged = true;
      if (m.h.type == ping && m.h.sender == me && ping != INT32_MIN) pinged = true;
    }
  }
  CHECK(me != INT32_MIN);
  CHECK(ponged);  // the server's ping answered from the tracker it named
  CHECK(pinged);  // and the client pings the server itself
  for (const auto& m : peer.got) CHECK(m.h.type != vrpn::kUdpDescription);  // tcp:// is TCP-only
  src->stop();
  ::close(listener);
}
