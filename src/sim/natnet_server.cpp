#include "skein/sim/natnet_server.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <random>
#include <stdexcept>

#include "skein/rt/clock.hpp"

namespace skein::sim {
namespace nn = mocap::natnet;
namespace {

// Little-endian appender; the wire layout is written here from the protocol facts.
class Writer {
 public:
  explicit Writer(std::uint16_t message_id) {
    put<std::uint16_t>(message_id);
    put<std::uint16_t>(0);
  }
  template <class T>
  void put(T v) {
    const std::size_t at = b_.size();
    b_.resize(at + sizeof(T));
    std::memcpy(b_.data() + at, &v, sizeof(T));
  }
  void str(const std::string& s) {
    b_.insert(b_.end(), s.begin(), s.end());
    b_.push_back(0);
  }
  void bytes(const std::uint8_t* p, std::size_t n) { b_.insert(b_.end(), p, p + n); }
  std::size_t size() const { return b_.size(); }
  void reserve(std::size_t n) { b_.reserve(n); }
  // A placeholder int32 to patch later (4.1 byte counts).
  std::size_t mark() {
    put<std::int32_t>(0);
    return b_.size();
  }
  void patch_count(std::size_t mark_end) {
    const auto n = static_cast<std::int32_t>(b_.size() - mark_end);
    std::memcpy(b_.data() + mark_end - 4, &n, 4);
  }
  std::vector<std::uint8_t> finish() {
    if (b_.size() > nn::kMaxPacket)
      throw std::invalid_argument("natnet: a packet of " + std::to_string(b_.size()) +
                                  " bytes is over one datagram (max " +
                                  std::to_string(nn::kMaxPacket) + ")");
    const auto n = static_cast<std::uint16_t>(b_.size() - 4);
    std::memcpy(b_.data() + 2, &n, 2);
    return std::move(b_);
  }

 private:
  std::vector<std::uint8_t> b_;
};

sockaddr_in make_addr(const std::string& ip, int port) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  if (inet_pton(AF_INET, ip.c_str(), &a.sin_addr) != 1)
    throw std::runtime_error("natnet server: bad IPv4 address '" + ip + "'");
  return a;
}

bool same(const sockaddr_in& a, const sockaddr_in& b) {
  return a.sin_addr.s_addr == b.sin_addr.s_addr && a.sin_port == b.sin_port;
}

constexpr std::int64_t kClientExpiryNs = 10'000'000'000;

}  // namespace

std::vector<std::uint8_t> encode_server_info(const ServerInfoIn& s) {
  Writer w(nn::kServerInfo);
  std::uint8_t name[256] = {};
  std::memcpy(name, s.name.data(), std::min<std::size_t>(s.name.size(), 255));
  w.bytes(name, 256);
  w.bytes(s.app_version.data(), 4);
  const std::uint8_t ver[4] = {static_cast<std::uint8_t>(s.version.major),
                               static_cast<std::uint8_t>(s.version.minor), 0, 0};
  w.bytes(ver, 4);
  w.put<std::uint64_t>(s.clock_hz);
  w.put<std::uint16_t>(s.data_port);
  w.put<std::uint8_t>(s.multicast ? 1 : 0);
  w.bytes(s.multicast_group.data(), 4);
  return w.finish();
}

std::vector<std::uint8_t> encode_model_def(nn::Version v, const std::vector<NatNetModel>& models) {
  if (!v.supported()) throw std::invalid_argument("natnet: unsupported version");
  const bool sized = v.has_byte_counts();
  Writer w(nn::kModelDef);
  w.put<std::int32_t>(static_cast<std::int32_t>(models.size()));
  for (const NatNetModel& m : models) {
    w.put<std::int32_t>(1);  // rigid body
    const std::size_t mk = sized ? w.mark() : 0;
    w.str(m.name);
    w.put<std::int32_t>(m.id);
    w.put<std::int32_t>(-1);  // parent
    for (int i = 0; i < 3; ++i) w.put<float>(0.0f);
    if (v.major > 4 || (v.major == 4 && v.minor >= 2))
      for (int i = 0; i < 4; ++i) w.put<float>(i == 3 ? 1.0f : 0.0f);
    w.put<std::int32_t>(0);  // nMarkers (no offsets, labels or names follow)
    if (sized) w.patch_count(mk);
  }
  return w.finish();
}

namespace {
// The frame with its transmit stamp and frameParams given apart (send_frame stamps them without
// copying a 1000-body FrameIn).
std::vector<std::uint8_t> encode_frame_as(nn::Version v, const FrameIn& f, std::uint64_t transmit,
                                          std::int16_t frame_params) {
  if (!v.supported()) throw std::invalid_argument("natnet: unsupported version");
  const bool sized = v.has_byte_counts();
  Writer w(nn::kFrameOfData);
  w.reserve(128 + 38 * f.bodies.size() + 28 * f.labeled.size());
  auto count = [&](std::size_t n) {
    w.put<std::int32_t>(static_cast<std::int32_t>(n));
    return sized ? w.mark() : std::size_t{0};
  };
  auto close = [&](std::size_t mk) {
    if (sized) w.patch_count(mk);
  };
  w.put<std::int32_t>(f.frame);

  std::size_t mk = count(f.marker_sets.size());
  for (const NatNetMarkerSet& ms : f.marker_sets) {
    w.str(ms.name);
    w.put<std::int32_t>(static_cast<std::int32_t>(ms.markers.size()));
    for (const auto& p : ms.markers)
      for (float c : p) w.put<float>(c);
  }
  close(mk);

  mk = count(f.unlabeled.size());
  for (const auto& p : f.unlabeled)
    for (float c : p) w.put<float>(c);
  close(mk);

  mk = count(f.bodies.size());
  for (const NatNetFrameBody& b : f.bodies) {
    w.put<std::int32_t>(b.id);
    w.put<float>(static_cast<float>(b.position.x()));
    w.put<float>(static_cast<float>(b.position.y()));
    w.put<float>(static_cast<float>(b.position.z()));
    w.put<float>(static_cast<float>(b.orientation.x()));
    w.put<float>(static_cast<float>(b.orientation.y()));
    w.put<float>(static_cast<float>(b.orientation.z()));
    w.put<float>(static_cast<float>(b.orientation.w()));
    w.put<float>(b.mean_error);
    w.put<std::int16_t>(b.valid ? 1 : 0);
  }
  close(mk);

  close(count(0));             // skeletons
  if (sized) close(count(0));  // assets (4.1+)

  mk = count(f.labeled.size());
  for (const NatNetLabeledMarker& m : f.labeled) {
    w.put<std::int32_t>(m.id);
    for (float c : m.position) w.put<float>(c);
    w.put<float>(m.size);
    w.put<std::int16_t>(m.params);
    w.put<float>(m.residual);
  }
  close(mk);

  close(count(0));  // force plates
  close(count(0));  // devices

  w.put<std::uint32_t>(f.timecode);
  w.put<std::uint32_t>(f.timecode_sub);
  w.put<double>(f.timestamp);
  w.put<std::uint64_t>(f.mid_exposure);
  w.put<std::uint64_t>(f.data_received);
  w.put<std::uint64_t>(transmit);
  if (sized) {
    w.put<std::uint32_t>(f.precision_secs);
    w.put<std::uint32_t>(f.precision_frac);
  }
  w.put<std::int16_t>(frame_params);
  w.put<std::int32_t>(0);  // endOfData
  // Motive sends a frame as one datagram (nDataBytes is a uint16; NatNetLib's packet buffer is
  // kMaxPacket): there is no way to split one, so a frame that does not fit cannot be sent.
  if (w.size() > nn::kMaxPacket)
    throw std::invalid_argument(
        "natnet: a frame of " + std::to_string(f.bodies.size()) + " rigid bodies, " +
        std::to_string(f.labeled.size()) + " labeled markers is " + std::to_string(w.size()) +
        " bytes, over one datagram (max " + std::to_string(nn::kMaxPacket) + ")");
  return w.finish();
}
}  // namespace

std::vector<std::uint8_t> encode_frame(nn::Version v, const FrameIn& f) {
  return encode_frame_as(v, f, f.transmit, f.frame_params);
}

std::vector<int> streaming_ids(const std::vector<config::DroneConfig>& drones,
                               const std::vector<int>& configured, bool shuffle,
                               std::uint32_t seed) {
  std::vector<int> ids;
  if (!configured.empty()) {
    if (configured.size() != drones.size())
      throw std::invalid_argument("sim.natnet.ids: " + std::to_string(configured.size()) +
                                  " ids for " + std::to_string(drones.size()) + " drones");
    ids = configured;
  } else {
    for (std::size_t i = 0; i < drones.size(); ++i)
      ids.push_back(drones[i].body_id >= 0 ? drones[i].body_id : static_cast<int>(i) + 1);
    if (shuffle) {
      for (std::size_t i = 0; i < ids.size(); ++i) ids[i] = static_cast<int>(i) + 1;
      std::mt19937 rng(seed);
      // Fisher-Yates until no id equals its list position (N >= 2), so a binding by position
      // can never pass by luck.
      for (int tries = 0; tries < 100; ++tries) {
        std::shuffle(ids.begin(), ids.end(), rng);
        bool moved = true;
        for (std::size_t i = 0; i < ids.size(); ++i)
          moved = moved && ids[i] != static_cast<int>(i) + 1;
        if (moved || ids.size() < 2) break;
      }
    }
  }
  for (std::size_t i = 0; i < ids.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (ids[i] == ids[j])
        throw std::invalid_argument("sim.natnet.ids: two drones on streaming id " +
                                    std::to_string(ids[i]) + " (" + drones[j].name + ", " +
                                    drones[i].name + ")");
  return ids;
}

NatNetServer::NatNetServer(const config::MocapConfig& cfg, nn::Version version,
                           std::vector<NatNetModel> models, std::uint64_t clock_hz)
    : cfg_(cfg), version_(version), models_(std::move(models)), clock_hz_(clock_hz) {
  if (!version_.supported()) throw std::runtime_error("natnet server: unsupported version");
  if (clock_hz_ == 0) throw std::runtime_error("natnet server: clock_hz must be > 0");
  const sockaddr_in local = make_addr(cfg.server_ip, cfg.command_port);
  cmd_fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (cmd_fd_ < 0)
    throw std::runtime_error("natnet server: socket: " + std::string(strerror(errno)));
  const int one = 1;
  ::setsockopt(cmd_fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  if (::bind(cmd_fd_, reinterpret_cast<const sockaddr*>(&local), sizeof local) != 0) {
    const std::string err = strerror(errno);
    ::close(cmd_fd_);
    throw std::runtime_error("natnet server: bind " + cfg.server_ip + ":" +
                             std::to_string(cfg.command_port) + ": " + err);
  }
  if (cfg.multicast) {
    mc_addr_ = make_addr(cfg.multicast_group, cfg.data_port);
    mc_fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    const std::string ifc =
        cfg.multicast_interface.empty() ? cfg.server_ip : cfg.multicast_interface;
    in_addr ifa{};
    const unsigned char loop = 1, ttl = 1;
    if (mc_fd_ < 0 || inet_pton(AF_INET, ifc.c_str(), &ifa) != 1 ||
        ::setsockopt(mc_fd_, IPPROTO_IP, IP_MULTICAST_IF, &ifa, sizeof ifa) != 0 ||
        ::setsockopt(mc_fd_, IPPROTO_IP, IP_MULTICAST_LOOP, &loop, sizeof loop) != 0 ||
        ::setsockopt(mc_fd_, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, sizeof ttl) != 0) {
      const std::string err = strerror(errno);
      if (mc_fd_ >= 0) ::close(mc_fd_);
      ::close(cmd_fd_);
      throw std::runtime_error("natnet server: multicast setup on interface '" + ifc + "': " + err);
    }
  }
}

NatNetServer::~NatNetServer() {
  if (cmd_fd_ >= 0) ::close(cmd_fd_);
  if (mc_fd_ >= 0) ::close(mc_fd_);
}

std::uint64_t NatNetServer::ticks() const noexcept {
  const auto ns = static_cast<unsigned __int128>(rt::mono_ns());
  return static_cast<std::uint64_t>(ns * clock_hz_ / 1'000'000'000u);
}

void NatNetServer::poll() {
  poll(rt::mono_ns());
}

void NatNetServer::poll(std::int64_t now_ns) {
  std::uint8_t buf[nn::kMaxPacket + 1];
  for (;;) {
    sockaddr_in from{};
    socklen_t len = sizeof from;
    const ssize_t n =
        ::recvfrom(cmd_fd_, buf, sizeof buf, 0, reinterpret_cast<sockaddr*>(&from), &len);
    if (n < 0) break;  // EAGAIN (or a transient error): nothing more now
    handle(buf, static_cast<std::size_t>(n), from, now_ns);
  }
  std::erase_if(clients_,
                [&](const Client& c) { return now_ns - c.last_seen_ns > kClientExpiryNs; });
}

void NatNetServer::handle(const std::uint8_t* p, std::size_t n, const sockaddr_in& from,
                          std::int64_t now) {
  nn::Header h;
  if (nn::read_header({p, n}, h)) {
    ++malformed_;
    return;
  }
  Client* known = nullptr;
  for (Client& c : clients_)
    if (same(c.addr, from)) known = &c;
  if (known != nullptr) known->last_seen_ns = now;  // any packet refreshes the client

  switch (h.id) {
    case nn::kConnect: {
      // Strict, as servers that parse the whole sender record are: a CONNECT without the full
      // 264-byte record (e.g. an open client's "Ping\0") gets no SERVERINFO at all.
      nn::SenderInfo sender;
      if (const nn::Error e = nn::decode_connect({p, n}, sender)) {
        if (short_connects_++ == 0) {
          char ip[INET_ADDRSTRLEN] = {};
          inet_ntop(AF_INET, &from.sin_addr, ip, sizeof ip);
          std::fprintf(stderr,
                       "skein-sim: natnet: CONNECT from %s:%d with a %u-byte payload ignored "
                       "(%s): a server wants the 264-byte sender record (logged once)\n",
                       ip, ntohs(from.sin_port), static_cast<unsigned>(h.n_bytes),
                       e.message().c_str());
        }
        break;
      }
      if (known == nullptr) clients_.push_back({from, now});
      ServerInfoIn si;
      si.version = version_;
      si.clock_hz = clock_hz_;
      si.data_port = static_cast<std::uint16_t>(cfg_.data_port);
      si.multicast = cfg_.multicast;
      in_addr g{};
      if (inet_pton(AF_INET, cfg_.multicast_group.c_str(), &g) == 1)
        std::memcpy(si.multicast_group.data(), &g, 4);
      reply(encode_server_info(si), from);
      break;
    }
    case nn::kRequestModelDef:
      reply(encode_model_def(version_, models_), from);
      models_changed_ = false;
      break;
    case nn::kKeepAlive:
      break;
    case nn::kDisconnect:
      std::erase_if(clients_, [&](const Client& c) { return same(c.addr, from); });
      break;
    case nn::kEchoRequest: {
      Writer w(nn::kEchoResponse);
      std::uint8_t echoed[8] = {};
      std::memcpy(echoed, p + 4, std::min<std::size_t>(h.n_bytes, 8));
      w.bytes(echoed, 8);
      w.put<std::uint64_t>(ticks());
      reply(w.finish(), from);
      break;
    }
    default:
      reply(Writer(nn::kUnrecognizedRequest).finish(), from);
  }
}

void NatNetServer::reply(const std::vector<std::uint8_t>& pkt, const sockaddr_in& to) {
  ::sendto(cmd_fd_, pkt.data(), pkt.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to);
}

void NatNetServer::set_models(std::vector<NatNetModel> models) {
  bool same = models.size() == models_.size();
  for (std::size_t i = 0; same && i < models.size(); ++i)
    same = models[i].name == models_[i].name && models[i].id == models_[i].id;
  models_ = std::move(models);
  if (!same) models_changed_ = true;
}

void NatNetServer::send_frame(const FrameIn& f) {
  // transmit 0: "now", stamped here.
  const std::vector<std::uint8_t> pkt = encode_frame_as(
      version_, f, f.transmit == 0 ? ticks() : f.transmit,
      static_cast<std::int16_t>(f.frame_params | (models_changed_ ? nn::kFrameModelsChanged : 0)));
  if (mc_fd_ >= 0) {  // multicast mode (as Motive): the group only, no unicast copies
    ::sendto(mc_fd_, pkt.data(), pkt.size(), 0, reinterpret_cast<const sockaddr*>(&mc_addr_),
             sizeof mc_addr_);
    return;
  }
  for (const Client& c : clients_) reply(pkt, c.addr);
}

}  // namespace skein::sim
