#include "skein/mocap/vrpn_client.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <ctime>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <unordered_map>

#include "skein/core/geometry.hpp"
#include "skein/mocap/body_stats.hpp"
#include "skein/mocap/vrpn.hpp"
#include "skein/rt/clock.hpp"
#include "skein/rt/realtime.hpp"

namespace skein::mocap {
namespace {

class VrpnSource final : public Source {
 public:
  VrpnSource(const SourceOptions& cfg, std::vector<BodyBinding> bindings, PoseBuffer& buf)
      : cfg_(cfg), bindings_(std::move(bindings)), buffer_(buf), stats_(bindings_.size()) {
    if (inet_pton(AF_INET, cfg_.server_ip.c_str(), &server_.sin_addr) != 1)
      throw std::runtime_error("vrpn: server address '" + cfg_.server_ip + "' is not IPv4");
    server_.sin_family = AF_INET;
    server_.sin_port = htons(static_cast<std::uint16_t>(cfg_.vrpn_port));
    write_waiting();
  }
  ~VrpnSource() override { stop(); }

  void start() override {
    if (thread_.joinable()) return;
    running_ = true;
    tid_.clear();
    thread_ = std::thread([this] {
      tid_.publish();
      run();
    });
    rt::set_thread_name(thread_.native_handle(), "skein-mocap");
  }

  int set_nice(int nice) noexcept override {
    if (!thread_.joinable()) return ESRCH;
    return rt::set_nice(tid_.wait(), nice);
  }

  void stop() override {
    running_ = false;
    if (thread_.joinable()) thread_.join();
  }

  SourceStats stats() const override {
    SourceStats s;
    s.protocol = "vrpn " + std::string(vrpn::kMagic.substr(11));
    s.connected = connected_.load();
    s.frames = frames_.load();
    s.malformed = malformed_.load();
    s.unknown_body = unknown_body_.load();
    s.reconnects = reconnects_.load();
    s.pings = pings_.load();
    s.pongs = pongs_.load();
    s.ping_rtt_ms = static_cast<double>(rtt_ns_.load()) / 1e6;
    s.ping_rtt_max_ms = static_cast<double>(rtt_max_ns_.load()) / 1e6;
    const std::int64_t oldest = oldest_unanswered_ns_.load();
    s.pong_overdue = connected_.load() && oldest > 0 &&
                     rt::mono_ns() - oldest >= static_cast<std::int64_t>(vrpn::kPongWarnS * 1e9);
    for (std::size_t i = 0; i < bindings_.size(); ++i) {
      s.bodies.push_back(stats_[i].snapshot(bindings_[i].name));
      const core::BindingState st = buffer_.read_binding(bindings_[i].slot);  // lock-free
      char why[200];
      core::describe(st, why, sizeof why);
      s.bodies.back().binding = core::to_string(st.state);
      s.bodies.back().binding_detail = why;
    }
    return s;
  }

 private:
  // A tracker is bound once the server's SENDER_DESCRIPTION (type -1) names it: sender ids are
  // allocated per side and per connection and map to their stable names only through those
  // messages (VRPN Protocol.md, Ryan Pavlik / Collabora 2018: "Sender IDs and message type IDs
  // are dynamically allocated ... between different connections ... communicated via
  // SENDER_DESCRIPTION"). Until then, and again from each new connection, `waiting`: start is
  // refused with "waiting for the server to name tracker 'uav3'".
  void write_waiting() {
    for (const BodyBinding& b : bindings_) write_state(b, core::BindState::waiting);
  }
  void write_state(const BodyBinding& b, core::BindState state) {
    core::BindingState st;
    st.state = state;
    st.tracker = true;
    core::BindingState::set(st.name, b.name);
    buffer_.write_binding(b.slot, st);
  }

  void run() {
    bool first = true;
    while (running_) {
      const int fd = connect_to_server();
      if (fd < 0) {
        sleep_while_running(500);
        continue;
      }
      if (!first) reconnects_.fetch_add(1);
      first = false;
      session(fd);
      ::close(fd);
      connected_ = false;
      if (running_) sleep_while_running(200);
    }
  }

  void sleep_while_running(int ms) {
    for (int i = 0; i < ms / 20 && running_; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }

  // Non-blocking connect with a 1 s bound, so stop() stays prompt.
  int connect_to_server() {
    const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
    if (fd < 0) return -1;
    if (cfg_.local_ip != "0.0.0.0" && !cfg_.local_ip.empty()) {
      sockaddr_in local{};
      local.sin_family = AF_INET;
      if (inet_pton(AF_INET, cfg_.local_ip.c_str(), &local.sin_addr) == 1)
        ::bind(fd, reinterpret_cast<sockaddr*>(&local), sizeof local);
    }
    int r = ::connect(fd, reinterpret_cast<const sockaddr*>(&server_), sizeof server_);
    if (r < 0 && errno == EINPROGRESS) {
      pollfd p{fd, POLLOUT, 0};
      r = ::poll(&p, 1, 1000) == 1 ? 0 : -1;
      int err = 0;
      socklen_t len = sizeof err;
      if (r == 0 && (::getsockopt(fd, SOL_SOCKET, SO_ERROR, &err, &len) < 0 || err != 0)) r = -1;
    }
    if (r < 0) {
      ::close(fd);
      return -1;
    }
    const int one = 1;
    ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    return fd;
  }

  bool send_all(int fd, const std::vector<std::uint8_t>& m) {
    return ::send(fd, m.data(), m.size(), MSG_NOSIGNAL | MSG_DONTWAIT) ==
           static_cast<ssize_t>(m.size());
  }

  // After the server's cookie, as the library's endpoints do (vrpn.hpp): our sender descriptions
  // (one per bound tracker, ids = binding index) and type descriptions (ping 0, pong 1). A
  // `tcp://` connection is TCP-only: no UDP description.
  bool describe(int fd) {
    std::int32_t seq = 0;
    for (std::size_t i = 0; i < bindings_.size(); ++i)
      if (!send_all(fd,
                    vrpn::encode_description(vrpn::kSenderDescription, static_cast<std::int32_t>(i),
                                             bindings_[i].name, 0, 0, seq++)))
        return false;
    return send_all(fd, vrpn::encode_description(vrpn::kTypeDescription, kOurPing,
                                                 std::string(vrpn::kPingType), 0, 0, seq++)) &&
           send_all(fd, vrpn::encode_description(vrpn::kTypeDescription, kOurPong,
                                                 std::string(vrpn::kPongType), 0, 0, seq++));
  }

  // Once a second, ONE ping per connection, from the bound trackers in turn (round-robin over
  // the ones the server has named). The library's device remotes each ping for themselves
  // (vrpn_BaseClassUnique::client_mainloop: one ping a second per device, until its first pong);
  // client_src/vrpn_ping.C times a whole connection with one sender. Liveness and the round trip
  // are the connection's, so one ping a second measures them for 1000 trackers at the cost of
  // one; taking the senders in turn still checks every tracker's handler over time. A tracker the
  // server never named is never pinged (the server answers only the devices it serves). Each pong
  // is matched to the oldest unanswered ping of its tracker: the server answers in order on one
  // TCP stream. Returns false on a send error; `sent` says whether a tracker could be pinged.
  bool ping_next(int fd, std::int64_t now, bool& sent) {
    sent = false;
    const std::size_t n = bindings_.size();
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t i = (next_pinger_ + k) % n;
      if (!named_[i]) continue;
      if (!send_all(fd, vrpn::encode_message(static_cast<std::int32_t>(i), kOurPing, 0, 0, 0, {})))
        return false;
      next_pinger_ = (i + 1) % n;
      pings_.fetch_add(1, std::memory_order_relaxed);
      auto& q = outstanding_[i];
      if (q.size() >= kMaxOutstanding) q.erase(q.begin());
      q.push_back(now);
      update_oldest();
      sent = true;
      return true;
    }
    return true;
  }

  void update_oldest() {
    std::int64_t oldest = 0;
    for (const auto& q : outstanding_)
      if (!q.empty() && (oldest == 0 || q.front() < oldest)) oldest = q.front();
    oldest_unanswered_ns_ = oldest;
  }

  void on_pong(int slot, std::int64_t now) {
    if (slot < 0) return;
    auto& q = outstanding_[static_cast<std::size_t>(slot)];
    if (q.empty()) return;
    const std::int64_t rtt = now - q.front();
    q.erase(q.begin());
    pongs_.fetch_add(1, std::memory_order_relaxed);
    rtt_ns_ = rtt;
    if (rtt > rtt_max_ns_.load()) rtt_max_ns_ = rtt;
    update_oldest();
  }

  // One connection: cookies, then messages until EOF, an error or stop().
  void session(int fd) {
    const auto cookie = vrpn::make_cookie();
    if (::send(fd, cookie.data(), cookie.size(), MSG_NOSIGNAL) !=
        static_cast<ssize_t>(cookie.size()))
      return;
    senders_.clear();
    write_waiting();
    pos_quat_type_ = ping_type_ = pong_type_ = INT32_MIN;
    outstanding_.assign(bindings_.size(), {});
    named_.assign(bindings_.size(), 0);
    next_pinger_ = 0;
    oldest_unanswered_ns_ = 0;
    std::int64_t next_ping = 0;
    fd_ = fd;
    std::vector<std::uint8_t> buf;
    buf.reserve(1 << 16);
    bool cookie_ok = false;
    std::uint8_t chunk[16384];
    while (running_) {
      if (cookie_ok) {
        const std::int64_t now = rt::mono_ns();
        if (now >= next_ping) {
          bool sent = false;
          if (!ping_next(fd, now, sent)) return;
          if (sent) next_ping = now + 1'000'000'000;  // else: again once a tracker is named
        }
      }
      pollfd p{fd, POLLIN, 0};
      const int pr = ::poll(&p, 1, 100);
      if (pr < 0 && errno != EINTR) return;
      if (pr <= 0) continue;
      const ssize_t n = ::recv(fd, chunk, sizeof chunk, 0);
      if (n == 0) return;  // server closed
      if (n < 0) {
        if (errno == EAGAIN || errno == EINTR) continue;
        return;
      }
      const std::int64_t rx_ns = rt::mono_ns();
      const std::int64_t rx_wall_ns = rt::clock_ns(CLOCK_REALTIME);
      buf.insert(buf.end(), chunk, chunk + n);
      std::size_t off = 0;
      if (!cookie_ok) {
        if (buf.size() < vrpn::kCookieSize) continue;
        if (!vrpn::check_cookie({buf.data(), vrpn::kCookieSize}).empty()) {
          malformed_.fetch_add(1);
          return;
        }
        cookie_ok = true;
        connected_ = true;
        off = vrpn::kCookieSize;
        if (!describe(fd)) return;
      }
      bool any_pose = false;
      while (true) {
        vrpn::Message m;
        std::string_view err;
        const auto st = vrpn::parse_message({buf.data() + off, buf.size() - off}, m, err);
        if (st == vrpn::Parse::need_more) break;
        if (st == vrpn::Parse::error) {  // framing lost: nothing after this can be trusted
          malformed_.fetch_add(1);
          return;
        }
        any_pose |= handle(m, rx_ns, rx_wall_ns);
        off += m.consumed;
      }
      buf.erase(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(off));
      if (any_pose && on_frame_) on_frame_(rx_ns);
    }
  }

  // Returns true if a bound pose was written.
  bool handle(const vrpn::Message& m, std::int64_t rx_ns, std::int64_t rx_wall_ns) {
    std::string_view err;
    const auto& h = m.header;
    if (h.type == vrpn::kSenderDescription || h.type == vrpn::kTypeDescription) {
      std::string_view name;
      if (!vrpn::parse_description(m.body, name, err)) {
        malformed_.fetch_add(1);
        return false;
      }
      if (h.type == vrpn::kTypeDescription) {
        if (name == vrpn::kPosQuatType) pos_quat_type_ = h.sender;
        if (name == vrpn::kPingType) ping_type_ = h.sender;
        if (name == vrpn::kPongType) pong_type_ = h.sender;
        return false;
      }
      int slot = -1;
      for (std::size_t i = 0; i < bindings_.size(); ++i)
        if (bindings_[i].name == name) slot = static_cast<int>(i);
      senders_[h.sender] = slot;
      if (slot >= 0) {
        named_[static_cast<std::size_t>(slot)] = 1;
        write_state(bindings_[static_cast<std::size_t>(slot)], core::BindState::bound_by_name);
        if (on_binding_)
          on_binding_("vrpn: tracker '" + std::string(name) + "' named by the server (bound)");
      }
      return false;
    }
    if (h.type >= 0 && (h.type == pong_type_ || h.type == ping_type_)) {
      const auto s = senders_.find(h.sender);
      const int slot = s == senders_.end() ? -1 : s->second;
      if (h.type == pong_type_) {
        on_pong(slot, rx_ns);
      } else if (slot >= 0) {  // a server's ping (the library's servers send none): answer it
        send_all(fd_, vrpn::encode_message(slot, kOurPong, 0, 0, 0, {}));
      }
      return false;
    }
    if (h.type < 0 || h.type != pos_quat_type_) return false;  // other system/user messages
    const auto it = senders_.find(h.sender);
    if (it == senders_.end() || it->second < 0) {
      unknown_body_.fetch_add(1);
      return false;
    }
    vrpn::PosQuat pq;
    if (!vrpn::parse_pos_quat(m.body, pq, err)) {
      malformed_.fetch_add(1);
      return false;
    }
    if (pq.sensor != 0) return false;  // a rigid body is sensor 0 of its tracker
    frames_.fetch_add(1, std::memory_order_relaxed);
    const auto& b = bindings_[static_cast<std::size_t>(it->second)];
    // The message time is the server's wall clock at capture; use it when plausible (same host
    // or synchronised clocks), else the age is unknown and receive time stands in.
    const std::int64_t msg_wall_ns =
        std::int64_t{h.sec} * 1'000'000'000 + std::int64_t{h.usec} * 1000;
    const std::int64_t age = rx_wall_ns - msg_wall_ns;
    const BodySample s =
        make_sample(core::pose_from_mocap(
                        core::Vec3(pq.pos[0], pq.pos[1], pq.pos[2]),
                        core::Quat(pq.quat[3], pq.quat[0], pq.quat[1], pq.quat[2]), cfg_.up_axis),
                    rx_ns, (age >= 0 && age < 1'000'000'000) ? rx_ns - age : rx_ns,
                    static_cast<std::uint32_t>(h.sequence), true);
    buffer_.write(b.slot, s);
    stats_[static_cast<std::size_t>(it->second)].on_sample(s.receive_ns, s.capture_ns, true);
    return true;
  }

  SourceOptions cfg_;
  std::vector<BodyBinding> bindings_;
  PoseBuffer& buffer_;
  std::vector<BodyStatsAccumulator> stats_;
  sockaddr_in server_{};
  std::thread thread_;
  rt::ThreadId tid_;  // the receiver thread's kernel id (published by the thread itself)
  std::atomic<bool> running_{false};
  std::atomic<bool> connected_{false};
  std::atomic<std::uint64_t> frames_{0}, malformed_{0}, unknown_body_{0}, reconnects_{0};
  std::atomic<std::uint64_t> pings_{0}, pongs_{0};
  std::atomic<std::int64_t> rtt_ns_{0}, rtt_max_ns_{0}, oldest_unanswered_ns_{0};
  static constexpr std::int32_t kOurPing = 0, kOurPong = 1;  // our type ids
  static constexpr std::size_t kMaxOutstanding = 16;
  // receiver thread only
  std::unordered_map<std::int32_t, int> senders_;  // sender id -> binding index (-1: unbound)
  std::int32_t pos_quat_type_ = INT32_MIN, ping_type_ = INT32_MIN, pong_type_ = INT32_MIN;
  std::vector<std::vector<std::int64_t>> outstanding_;  // per binding: unanswered ping times
  std::vector<char> named_;                             // per binding: the server named it
  std::size_t next_pinger_ = 0;                         // where the round-robin goes on
  int fd_ = -1;
};

}  // namespace

std::unique_ptr<Source> make_vrpn_source(const SourceOptions& cfg,
                                         std::vector<BodyBinding> bindings, PoseBuffer& buffer) {
  return std::make_unique<VrpnSource>(cfg, std::move(bindings), buffer);
}

}  // namespace skein::mocap
