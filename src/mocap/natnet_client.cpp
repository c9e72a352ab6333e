#include "skein/mocap/natnet_client.hpp"

#include "skein/mocap/body_stats.hpp"

#include <arpa/inet.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "skein/core/body_binding.hpp"
#include "skein/core/geometry.hpp"
#include "skein/mocap/natnet.hpp"
#include "skein/rt/clock.hpp"
#include "skein/rt/realtime.hpp"

namespace skein::mocap {
namespace {
namespace nn = natnet;

constexpr std::int64_t kSecond = 1'000'000'000;
constexpr std::int64_t kRetryNs = kSecond;          // CONNECT / MODELDEF retry, keepalive period
constexpr std::int64_t kReconnectNs = 2 * kSecond;  // no frame for this long -> re-CONNECT
constexpr int kPollMs = 20;                         // stop() latency bound

sockaddr_in make_addr(const std::string& ip, int port, const char* what) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  if (port < 0 || port > 65535)
    throw std::runtime_error(std::string("natnet: bad port for ") + what);
  if (inet_pton(AF_INET, ip.c_str(), &a.sin_addr) != 1)
    throw std::runtime_error(std::string("natnet: bad IPv4 address for ") + what + ": '" + ip +
                             "'");
  return a;
}

// Per-binding figures: written by the receiver thread, read by stats().
struct BodyState {
  BodyBinding binding;
  int id = -1;               // bound streaming id, -1 = unbound: no pose written (thread only)
  core::BindingState state;  // the last state published to the PoseBuffer (thread only)
  BodyStatsAccumulator stats;
};

// How one configured body binds against the server's model definitions (the rules of issue 12:
// the name through the definitions, the id by id, both given: they must agree).
core::BindingState resolve(const BodyBinding& b, const nn::ModelDef& md) {
  core::BindingState st;
  core::BindingState::set(st.name, b.name);
  st.id = b.id;
  const nn::RigidBodyDescription* by_name = nullptr;
  const nn::RigidBodyDescription* by_id = nullptr;
  for (const auto& d : md.rigid_bodies) {
    if (by_name == nullptr && !b.name.empty() && d.name == b.name) by_name = &d;
    if (by_id == nullptr && b.id >= 0 && d.id == b.id) by_id = &d;
  }
  if (b.name.empty()) {  // body_id alone
    st.state = by_id ? core::BindState::bound_by_id : core::BindState::id_missing;
    return st;
  }
  if (b.id < 0) {  // body_name alone (or the drone's name)
    st.state = by_name ? core::BindState::bound_by_name : core::BindState::name_missing;
    if (by_name) st.id = by_name->id;
    return st;
  }
  if (by_name != nullptr && by_name->id == b.id) {
    st.state = core::BindState::bound_by_name;
  } else if (by_id != nullptr) {
    st.state = core::BindState::disagree;
    core::BindingState::set(st.defined_name, by_id->name);
  } else {
    st.state = by_name ? core::BindState::id_missing : core::BindState::name_missing;
  }
  return st;
}

class NatNetSource final : public Source {
 public:
  NatNetSource(const SourceOptions& cfg, std::vector<BodyBinding> bindings, PoseBuffer& buf)
      : cfg_(cfg),
        buffer_(buf),
        n_bodies_(bindings.size()),
        bodies_(std::make_unique<BodyState[]>(bindings.size())),
        frame_(std::make_unique<nn::Frame>()) {
    for (std::size_t i = 0; i < n_bodies_; ++i) {
      BodyState& b = bodies_[i];
      b.binding = std::move(bindings[i]);
      // Nothing binds before the server's definitions: even a configured id is checked first.
      b.state.state = core::BindState::waiting;
      b.state.id = b.binding.id;
      core::BindingState::set(b.state.name, b.binding.name);
      buffer_.write_binding(b.binding.slot, b.state);
    }
    server_ = make_addr(cfg.server_ip, cfg.command_port, "mocap.server_ip");
  }
  ~NatNetSource() override {
    stop();
    close_sockets();
  }

  void start() override {
    if (thread_.joinable()) return;
    if (cmd_fd_ < 0) open_sockets();
    running_.store(true);
    tid_.clear();
    thread_ = std::thread([this] {
      tid_.publish();
      run();
    });
    rt::set_thread_name(thread_.native_handle(), "skein-mocap");
  }

  int set_fifo(int priority) noexcept override {
    if (!thread_.joinable()) return ESRCH;
    return rt::set_fifo(thread_.native_handle(), priority);
  }

  int set_nice(int nice) noexcept override {
    if (!thread_.joinable()) return ESRCH;
    return rt::set_nice(tid_.wait(), nice);
  }

  void stop() override {
    running_.store(false);
    if (thread_.joinable()) thread_.join();
  }

  SourceStats stats() const override {
    SourceStats s;
    {
      std::lock_guard<std::mutex> lk(protocol_mu_);
      s.protocol = protocol_;
    }
    s.connected = connected_.load(std::memory_order_relaxed);
    s.frames = frames_.load(std::memory_order_relaxed);
    s.malformed = malformed_.load(std::memory_order_relaxed);
    s.oversize = oversize_.load(std::memory_order_relaxed);
    s.unknown_source = unknown_source_.load(std::memory_order_relaxed);
    s.unexpected = unexpected_.load(std::memory_order_relaxed);
    s.unknown_body = unknown_body_.load(std::memory_order_relaxed);
    s.reconnects = reconnects_.load(std::memory_order_relaxed);
    for (std::size_t i = 0; i < n_bodies_; ++i) {
      const BodyBinding& b = bodies_[i].binding;
      s.bodies.push_back(
          bodies_[i].stats.snapshot(b.name.empty() ? "#" + std::to_string(b.id) : b.name));
      const core::BindingState st = buffer_.read_binding(b.slot);  // lock-free
      char why[200];
      core::describe(st, why, sizeof why);
      s.bodies.back().binding = core::to_string(st.state);
      s.bodies.back().binding_detail = why;
    }
    return s;
  }

 private:
  void open_sockets() {
    const sockaddr_in cmd_local = make_addr(cfg_.local_ip, 0, "mocap.local_ip");
    cmd_fd_ = bound_socket(cmd_local, false, "command");
    // Multicast: bind the group address (so only the group's datagrams arrive), join it on the
    // explicit interface. Unicast: bind local_ip:data_port.
    const sockaddr_in data_local =
        cfg_.multicast ? make_addr(cfg_.multicast_group, cfg_.data_port, "mocap.multicast_group")
                       : make_addr(cfg_.local_ip, cfg_.data_port, "mocap.local_ip");
    data_fd_ = bound_socket(data_local, true, "data");
    if (cfg_.multicast) {
      const std::string ifc =
          cfg_.multicast_interface.empty() ? cfg_.local_ip : cfg_.multicast_interface;
      ip_mreq m{};
      m.imr_multiaddr = data_local.sin_addr;
      if (inet_pton(AF_INET, ifc.c_str(), &m.imr_interface) != 1 ||
          ::setsockopt(data_fd_, IPPROTO_IP, IP_ADD_MEMBERSHIP, &m, sizeof m) != 0) {
        const std::string err = strerror(errno);
        close_sockets();
        throw std::runtime_error("natnet: join " + cfg_.multicast_group + " on interface '" + ifc +
                                 "': " + err);
      }
    }
  }

  int bound_socket(const sockaddr_in& a, bool reuse, const char* what) {
    const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (fd < 0) throw std::runtime_error(std::string("natnet: socket: ") + strerror(errno));
    const int one = 1;
    if (reuse) ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    const int rcvbuf = 1 << 20;
    ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
    if (::bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
      const std::string err = strerror(errno);
      ::close(fd);
      close_sockets();
      char ip[INET_ADDRSTRLEN] = {};
      inet_ntop(AF_INET, &a.sin_addr, ip, sizeof ip);
      throw std::runtime_error(std::string("natnet: bind ") + what + " socket " + ip + ":" +
                               std::to_string(ntohs(a.sin_port)) + ": " + err);
    }
    return fd;
  }

  void close_sockets() {
    if (cmd_fd_ >= 0) ::close(cmd_fd_);
    if (data_fd_ >= 0) ::close(data_fd_);
    cmd_fd_ = data_fd_ = -1;
  }

  // CONNECT carries the full sender record as NatNetLib sends it (the capture
  // connect_packet_v3.bin: 268 bytes, name zero-padded to 256): servers that parse the whole
  // record do not answer a short "Ping\0" one. The NatNet version claimed is 4.1.0.0, what
  // NaturalPoint's own SDK 4.1 client (NatNetClient.py, `tmp_version=[4,1,0,0]`) sends; the
  // server answers with its own version in SERVERINFO and every later parse follows that one
  // (3.0 .. 4.x are decoded), so an older server is read as it streams.
  void send_connect() {
    static const std::vector<std::uint8_t> pkt =
        nn::encode_connect({"skeind", {0, 1, 0, 0}, {4, 1, 0, 0}});
    ::sendto(cmd_fd_, pkt.data(), pkt.size(), 0, reinterpret_cast<const sockaddr*>(&server_),
             sizeof server_);
  }

  void send_simple(std::uint16_t id) {
    std::uint8_t pkt[4] = {static_cast<std::uint8_t>(id & 0xff), static_cast<std::uint8_t>(id >> 8),
                           0, 0};
    ::sendto(cmd_fd_, pkt, sizeof pkt, 0, reinterpret_cast<const sockaddr*>(&server_),
             sizeof server_);
  }

  bool unresolved() const {
    for (std::size_t i = 0; i < n_bodies_; ++i)
      if (bodies_[i].id < 0) return true;
    return false;
  }

  bool defined(int id) const noexcept {
    for (int d : defined_ids_)
      if (d == id) return true;
    return false;
  }

  void run() {
    pollfd fds[2] = {{cmd_fd_, POLLIN, 0}, {data_fd_, POLLIN, 0}};
    while (running_.load(std::memory_order_relaxed)) {
      tick(rt::mono_ns());
      if (::poll(fds, 2, kPollMs) <= 0) continue;
      for (const pollfd& p : fds)
        if (p.revents & POLLIN) drain(p.fd);
    }
    if (have_info_) send_simple(nn::kDisconnect);
  }

  // Timers: CONNECT until SERVERINFO, MODELDEF until names resolve, KEEPALIVE, reconnect.
  void tick(std::int64_t now) {
    if (!have_info_) {
      if (now - last_connect_ >= kRetryNs) {
        send_connect();
        last_connect_ = now;
      }
      return;
    }
    const std::int64_t last_activity = std::max(last_frame_, last_connect_);
    if (now - last_activity >= kReconnectNs) {
      send_connect();  // no frame for 2 s: start over
      last_connect_ = now;
      connected_.store(false, std::memory_order_relaxed);
      reconnects_.fetch_add(1, std::memory_order_relaxed);
    }
    if (want_modeldef_ && now - last_modeldef_ >= kRetryNs) {
      send_simple(nn::kRequestModelDef);
      last_modeldef_ = now;
    }
    if (!cfg_.multicast && now - last_keepalive_ >= kRetryNs) {
      send_simple(nn::kKeepAlive);
      last_keepalive_ = now;
    }
  }

  // Every datagram is used or counted once: oversize (MSG_TRUNC reports the real length, from
  // anyone), unknown_source (command socket: not from
  // server_ip:command_port; unicast data socket: not from server_ip; multicast data is filtered
  // by the group only, since Motive sends it from its interface address, which need not be
  // server_ip), then handle()'s reasons.
  void drain(int fd) {
    for (;;) {
      sockaddr_in from{};
      socklen_t len = sizeof from;
      const ssize_t n =
          ::recvfrom(fd, rx_, sizeof rx_, MSG_TRUNC, reinterpret_cast<sockaddr*>(&from), &len);
      if (n < 0) return;  // EAGAIN
      if (static_cast<std::size_t>(n) > nn::kMaxPacket) {
        oversize_.fetch_add(1, std::memory_order_relaxed);
        continue;
      }
      if (!from_server(fd, from, len)) {
        unknown_source_.fetch_add(1, std::memory_order_relaxed);
        continue;
      }
      handle(std::span<const std::uint8_t>(rx_, static_cast<std::size_t>(n)), rt::mono_ns());
    }
  }

  bool from_server(int fd, const sockaddr_in& from, socklen_t len) const noexcept {
    if (len < sizeof from || from.sin_family != AF_INET) return false;
    if (from.sin_addr.s_addr != server_.sin_addr.s_addr) return fd == data_fd_ && cfg_.multicast;
    return fd == data_fd_ || from.sin_port == server_.sin_port;
  }

  void handle(std::span<const std::uint8_t> pkt, std::int64_t now) {
    nn::Header h;
    if (nn::read_header(pkt, h)) {
      malformed_.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    switch (h.id) {
      case nn::kServerInfo:
        on_server_info(pkt, now);
        break;
      case nn::kModelDef:
        on_model_def(pkt);
        break;
      case nn::kFrameOfData:
        on_frame(pkt, now);
        break;
      default:  // echo responses, unrecognized-request replies, message strings
        unexpected_.fetch_add(1, std::memory_order_relaxed);
        break;
    }
  }

  void on_server_info(std::span<const std::uint8_t> pkt, std::int64_t now) {
    nn::ServerInfo si;
    if (nn::decode_server_info(pkt, si)) {
      malformed_.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    version_ = si.version();
    clock_hz_ = si.clock_hz;
    {
      std::lock_guard<std::mutex> lk(protocol_mu_);
      protocol_ = "natnet " + std::to_string(version_.major) + "." + std::to_string(version_.minor);
      if (!version_.supported()) protocol_ += " (unsupported)";
    }
    have_info_ = version_.supported();
    last_frame_ = now;                // the 2 s no-frame window starts at the handshake
    want_modeldef_ = true;            // every binding (ids too) is checked against the definitions
    last_modeldef_ = now - kRetryNs;  // request now
  }

  void on_model_def(std::span<const std::uint8_t> pkt) {
    if (!have_info_) {
      unexpected_.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    nn::ModelDef md;
    if (nn::decode_model_def(pkt, version_, md)) {
      malformed_.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    defined_ids_.clear();
    for (const auto& d : md.rigid_bodies) defined_ids_.push_back(d.id);
    std::vector<core::BindingState> states(n_bodies_);
    for (std::size_t i = 0; i < n_bodies_; ++i) states[i] = resolve(bodies_[i].binding, md);
    unbind_shared(states);
    for (std::size_t i = 0; i < n_bodies_; ++i) {
      BodyState& b = bodies_[i];
      const core::BindingState& st = states[i];
      // A body renamed away mid-flight is unbound here: no more poses, so the loop's mocap-loss
      // rules act on it.
      b.id = st.bound() ? st.id : -1;
      if (st.same_as(b.state)) continue;
      b.state = st;
      buffer_.write_binding(b.binding.slot, st);
      if (on_binding_) {
        char why[200];
        core::describe(st, why, sizeof why);
        const std::string who = b.binding.name.empty() ? "body_id " + std::to_string(b.binding.id)
                                                       : "'" + b.binding.name + "'";
        on_binding_(st.bound() ? "natnet: mocap body " + who + " " + core::to_string(st.state) +
                                     " (streaming id " + std::to_string(st.id) + ")"
                               : std::string("natnet: ") + why);
      }
    }
    // The frame's lookup, streaming id -> binding: a 1000-body frame finds each body in ~10
    // steps instead of a scan of every binding (5 x 10^5 comparisons a frame at 1000 drones).
    by_id_.clear();
    for (std::size_t i = 0; i < n_bodies_; ++i)
      if (bodies_[i].id >= 0) by_id_.emplace_back(bodies_[i].id, i);
    std::sort(by_id_.begin(), by_id_.end());  // (id, index): the first binding of an id first
    want_modeldef_ = false;
    defs_stale_ = false;
  }

  // Two bindings that resolve to one streaming id (drone A `body_id: 2`, drone B named 'uav2'
  // which the server defines as id 2; or two definitions sharing an id) would fly one drone on
  // the other's body: every binding on a shared id is unbound (shared_id), so start is refused
  // and no pose is written for any of them. `defined_name` names the other binding.
  void unbind_shared(std::vector<core::BindingState>& states) const {
    std::vector<bool> shared(states.size(), false);
    for (std::size_t i = 0; i < states.size(); ++i)
      for (std::size_t j = i + 1; j < states.size(); ++j)
        if (states[i].bound() && states[j].bound() && states[i].id == states[j].id) {
          if (!shared[i]) core::BindingState::set(states[i].defined_name, bodies_[j].binding.name);
          if (!shared[j]) core::BindingState::set(states[j].defined_name, bodies_[i].binding.name);
          shared[i] = shared[j] = true;
        }
    for (std::size_t i = 0; i < states.size(); ++i)
      if (shared[i]) states[i].state = core::BindState::shared_id;
  }

  // The hot path: decode into fixed storage, write each bound body (no allocation).
  void on_frame(std::span<const std::uint8_t> pkt, std::int64_t now) {
    if (!have_info_) {  // the version is not known yet
      unexpected_.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    nn::Frame& f = *frame_;
    if (nn::decode_frame(pkt, version_, f)) {
      malformed_.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    frames_.fetch_add(1, std::memory_order_relaxed);
    last_frame_ = now;
    // Motive flags a change of its model list in frameParams (0x02): ask for the definitions at
    // once, and until they arrive trust no name: an id may now belong to another body, so bodies
    // bound by name (or checked against one) get no pose (the loop's mocap-loss rules hold them
    // for that round trip). Bodies bound by a bare body_id keep flowing: the id is the user's word.
    // The rising edge counts (a server that keeps the bit set for a while, as skein-sim does
    // until it is asked again, is one change, not a stream of them).
    const bool changed = (f.frame_params & nn::kFrameModelsChanged) != 0;
    if (changed && !models_changed_bit_ && !defs_stale_) {
      defs_stale_ = true;
      want_modeldef_ = true;
      last_modeldef_ = now - kRetryNs;  // tick() sends the request now
    }
    models_changed_bit_ = changed;
    connected_.store(true, std::memory_order_relaxed);
    const double lat_s = f.system_latency_s(clock_hz_);
    const std::int64_t capture = lat_s >= 0 ? now - static_cast<std::int64_t>(lat_s * 1e9) : now;
    for (std::size_t k = 0; k < f.n_bodies; ++k) {
      const nn::RigidBody& rb = f.bodies[k];
      BodyState* b = nullptr;
      const auto it =
          std::lower_bound(by_id_.begin(), by_id_.end(), std::pair<int, std::size_t>(rb.id, 0));
      if (it != by_id_.end() && it->first == rb.id) b = &bodies_[it->second];
      if (b != nullptr && defs_stale_ && !b->binding.name.empty()) continue;
      if (b == nullptr) {
        unknown_body_.fetch_add(1, std::memory_order_relaxed);
        // A body the definitions do not name: a new model, ask again (tick() spaces requests).
        if (!defined(rb.id) || unresolved()) want_modeldef_ = true;
        continue;
      }
      const BodySample smp = make_sample(
          core::pose_from_mocap(core::Vec3(rb.x, rb.y, rb.z),
                                core::Quat(rb.qw, rb.qx, rb.qy, rb.qz), cfg_.up_axis),
          now, capture, static_cast<std::uint32_t>(f.frame_number), rb.tracking_valid());
      buffer_.write(b->binding.slot, smp);
      b->stats.on_sample(smp.receive_ns, smp.capture_ns, smp.valid);
    }
    if (on_frame_) on_frame_(now);
  }

  SourceOptions cfg_;
  PoseBuffer& buffer_;
  std::size_t n_bodies_;
  std::unique_ptr<BodyState[]> bodies_;
  std::unique_ptr<nn::Frame> frame_;
  sockaddr_in server_{};
  int cmd_fd_ = -1;
  int data_fd_ = -1;
  std::thread thread_;
  rt::ThreadId tid_;  // the receiver thread's kernel id (published by the thread itself)
  std::atomic<bool> running_{false};

  // Receiver-thread state.
  nn::Version version_{};
  std::uint64_t clock_hz_ = 0;
  bool have_info_ = false;
  bool want_modeldef_ = false;
  bool defs_stale_ = false;          // a frame flagged changed models; no MODELDEF since
  bool models_changed_bit_ = false;  // the previous frame's models-changed bit
  std::int64_t last_connect_ = -kRetryNs * 10;
  std::int64_t last_modeldef_ = 0;
  std::int64_t last_keepalive_ = 0;
  std::int64_t last_frame_ = 0;
  std::vector<int> defined_ids_;                    // rigid-body ids of the last MODELDEF
  std::vector<std::pair<int, std::size_t>> by_id_;  // (streaming id, binding), sorted
  std::uint8_t rx_[nn::kMaxPacket + 1];

  // Shared figures.
  mutable std::mutex protocol_mu_;
  std::string protocol_ = "natnet";
  std::atomic<bool> connected_{false};
  std::atomic<std::uint64_t> frames_{0}, malformed_{0}, unknown_body_{0}, reconnects_{0};
  std::atomic<std::uint64_t> oversize_{0}, unknown_source_{0}, unexpected_{0};
};

}  // namespace

std::unique_ptr<Source> make_natnet_source(const SourceOptions& cfg,
                                           std::vector<BodyBinding> bindings, PoseBuffer& buffer) {
  return std::make_unique<NatNetSource>(cfg, std::move(bindings), buffer);
}

}  // namespace skein::mocap
