// Over 500 lines on purpose: the request parser, the per-session limits and the asio accept/read
// loop share one Impl; the parser is pure and tested alone (parse_request).
// The control socket: JSON-lines requests from skeinctl, checked and forwarded to the loop
// (see control_socket.hpp). Runs on its own thread; never called from the loop.
#include "skein/daemon/control_socket.hpp"

#include <grp.h>
#include <pwd.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <spdlog/spdlog.h>
#include <boost/asio.hpp>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <list>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "skein/config/config.hpp"
#include "skein/core/cross_switch.hpp"
#include "skein/daemon/account_files.hpp"
#include "skein/rt/realtime.hpp"
#include "skein/tello/cidr.hpp"

namespace skein::daemon {

namespace asio = boost::asio;
using local_stream = asio::local::stream_protocol;
using nlohmann::json;

ReloadOutcome::ReloadOutcome() = default;
ReloadOutcome::ReloadOutcome(ReloadOutcome&&) noexcept = default;
ReloadOutcome& ReloadOutcome::operator=(ReloadOutcome&&) noexcept = default;
ReloadOutcome::~ReloadOutcome() = default;

// ---- pure parts ----------------------------------------------------------------------------

namespace {

std::string dump(const json& j) {
  return j.dump(-1, ' ', false, json::error_handler_t::replace);
}

const char* type_name(const json& v) {
  return v.type_name();
}

struct FieldSpec {
  const char* name;
  enum class Type { string, boolean, integer } type;
  bool required;
};

struct CmdSpec {
  ParsedRequest::Kind kind;
  OpKind op;  // for status: unused
  std::vector<FieldSpec> fields;
  /// The command's name: "status", "preflight", else the OpKind's (kOpKindNames).
  std::string_view cmd() const noexcept {
    if (kind == ParsedRequest::Kind::status) return "status";
    if (kind == ParsedRequest::Kind::preflight) return "preflight";
    return core::name_of(kOpKindNames, op);
  }
};

const std::vector<CmdSpec>& commands() {
  using T = FieldSpec::Type;
  using K = ParsedRequest::Kind;
  static const std::vector<CmdSpec> specs = {
      {K::status,
       OpKind::stop,
       {{"drones", T::string, false}, {"offset", T::integer, false}, {"limit", T::integer, false}}},
      {K::preflight, OpKind::stop, {}},
      {K::reload, OpKind::reload, {}},
      {K::op, OpKind::start, {{"formation", T::string, false}, {"trajectory", T::string, false}}},
      {K::op, OpKind::stop, {}},
      {K::op, OpKind::formation, {{"name", T::string, true}}},
      {K::op, OpKind::trajectory, {{"name", T::string, true}}},
      {K::op, OpKind::hold, {}},
      {K::op, OpKind::land, {{"drone", T::string, false}}},
      {K::op, OpKind::emergency, {{"confirm", T::boolean, true}}},
      {K::op, OpKind::identify, {{"drones", T::string, false}, {"axes", T::string, false}}},
  };
  return specs;
}

std::string command_list() {
  std::string s;
  for (const CmdSpec& c : commands()) {
    if (!s.empty()) s += ", ";
    s += c.cmd();
  }
  return s;
}

}  // namespace

std::variant<ParsedRequest, std::string> parse_request(std::string_view line, RequestError* why) {
  RequestError ignored = RequestError::none;
  RequestError& kind = why != nullptr ? *why : ignored;
  kind = RequestError::malformed_json;
  json j;
  try {
    j = json::parse(line.begin(), line.end());
  } catch (const json::exception& e) {
    std::string what = e.what();
    // "[json.exception.parse_error.101] parse error at ..." -> "parse error at ..."
    if (auto p = what.find("] "); p != std::string::npos) what = what.substr(p + 2);
    return "malformed JSON: " + what;
  }
  kind = RequestError::bad_request;
  if (!j.is_object()) return std::string("request must be a JSON object, got ") + type_name(j);
  auto cmd_it = j.find("cmd");
  if (cmd_it == j.end()) return std::string("missing field 'cmd'");
  if (!cmd_it->is_string())
    return std::string("field 'cmd' must be a string, got ") + type_name(*cmd_it);
  const std::string cmd = cmd_it->get<std::string>();
  const CmdSpec* spec = nullptr;
  for (const CmdSpec& c : commands())
    if (cmd == c.cmd()) spec = &c;
  if (spec == nullptr) {
    kind = RequestError::unknown_cmd;
    return "unknown cmd " + dump(json(cmd)) + " (known: " + command_list() + ")";
  }

  for (auto it = j.begin(); it != j.end(); ++it) {
    if (it.key() == "cmd") continue;
    bool known = false;
    for (const FieldSpec& f : spec->fields) known = known || it.key() == f.name;
    if (!known) return "unexpected field " + dump(json(it.key())) + " for cmd '" + cmd + "'";
  }
  ParsedRequest out;
  out.kind = spec->kind;
  out.op.kind = spec->op;
  for (const FieldSpec& f : spec->fields) {
    auto it = j.find(f.name);
    if (it == j.end()) {
      if (f.required) return std::string("missing field '") + f.name + "' for cmd '" + cmd + "'";
      continue;
    }
    if (f.type == FieldSpec::Type::boolean) {
      if (!it->is_boolean())
        return std::string("field '") + f.name + "' must be a boolean, got " + type_name(*it);
      continue;
    }
    if (f.type == FieldSpec::Type::integer) {
      if (!it->is_number_unsigned())
        return std::string("field '") + f.name + "' must be a non-negative integer, got " +
               (it->is_number() ? it->dump() : type_name(*it));
      continue;
    }
    if (!it->is_string())
      return std::string("field '") + f.name + "' must be a string, got " + type_name(*it);
    const std::string v = it->get<std::string>();
    // A status request's drone list stays on this side (no OpRequest field to fit).
    if (spec->kind == ParsedRequest::Kind::op && v.size() >= sizeof(OpRequest::arg))
      return std::string("field '") + f.name + "' is too long (" + std::to_string(v.size()) +
             " bytes, max " + std::to_string(sizeof(OpRequest::arg) - 1) + ")";
    if (v.find('\0') != std::string::npos)
      return std::string("field '") + f.name + "' contains a NUL character";
    if (f.required && v.empty()) return std::string("field '") + f.name + "' must not be empty";
  }
  if (spec->kind == ParsedRequest::Kind::status) {
    if (auto it = j.find("drones"); it != j.end()) {
      const std::string list = it->get<std::string>();
      for (std::size_t b = 0;;) {
        const std::size_t e = std::min(list.find(',', b), list.size());
        if (e == b)
          return std::string("field 'drones' has an empty name (a list is \"uav1,uav2\")");
        out.status.names.push_back(list.substr(b, e - b));
        if (e == list.size()) break;
        b = e + 1;
      }
    }
    if (auto it = j.find("offset"); it != j.end()) out.status.offset = it->get<std::size_t>();
    if (auto it = j.find("limit"); it != j.end()) {
      out.status.limit = it->get<std::size_t>();
      if (out.status.limit == 0) return std::string("field 'limit' must be at least 1");
    }
    kind = RequestError::none;
    return out;
  }
  switch (spec->op) {
    case OpKind::start:
      if (auto it = j.find("formation"); it != j.end())
        set_field(out.op.arg, it->get<std::string>());
      if (auto it = j.find("trajectory"); it != j.end())
        set_field(out.op.arg2, it->get<std::string>());
      break;
    case OpKind::formation:
    case OpKind::trajectory:
      set_field(out.op.arg, j["name"].get<std::string>());
      break;
    case OpKind::land:
      if (auto it = j.find("drone"); it != j.end()) set_field(out.op.arg, it->get<std::string>());
      break;
    case OpKind::emergency:
      if (!j["confirm"].get<bool>()) return std::string("emergency needs \"confirm\": true");
      break;
    case OpKind::identify:
      if (auto it = j.find("drones"); it != j.end()) set_field(out.op.arg, it->get<std::string>());
      if (auto it = j.find("axes"); it != j.end()) set_field(out.op.arg2, it->get<std::string>());
      break;
    default:
      break;
  }
  kind = RequestError::none;
  return out;
}

bool peer_allowed(uid_t uid, gid_t primary_gid, std::span<const gid_t> supplementary,
                  uid_t daemon_uid, std::optional<gid_t> group) noexcept {
  if (uid == 0 || uid == daemon_uid) return true;
  if (!group) return false;
  if (primary_gid == *group) return true;
  for (gid_t g : supplementary)
    if (g == *group) return true;
  return false;
}

#if SKEIN_LOCAL_ACCOUNTS
// The static build: the account files, not NSS (account_files.hpp says why).
std::vector<gid_t> groups_of(uid_t uid, gid_t primary_gid) {
  const auto name = accounts::user_name(accounts::read_text("/etc/passwd"), uid);
  if (!name) return {};
  return accounts::groups_of_user(accounts::read_text("/etc/group"), *name, primary_gid);
}
#else
std::vector<gid_t> groups_of(uid_t uid, gid_t primary_gid) {
  passwd pw{};
  passwd* res = nullptr;
  std::vector<char> buf(16384);
  if (::getpwuid_r(uid, &pw, buf.data(), buf.size(), &res) != 0 || res == nullptr) return {};
  int n = 64;
  std::vector<gid_t> groups(static_cast<std::size_t>(n));
  for (int attempt = 0; attempt < 4; ++attempt) {
    int count = n;
    if (::getgrouplist(pw.pw_name, primary_gid, groups.data(), &count) >= 0) {
      groups.resize(static_cast<std::size_t>(count));
      return groups;
    }
    if (count <= n || count > 65536) return {};
    n = count;
    groups.resize(static_cast<std::size_t>(n));
  }
  return {};
}
#endif

std::vector<std::pair<std::string, std::uint64_t>> counter_list(const ControlCounters& c) {
  std::vector<std::pair<std::string, std::uint64_t>> out;
  for (const auto& [counter, name] : kControlCounterNames)
    if (counter != ControlCounter::requests)
      out.emplace_back("control_" + std::string(name), c[counter]);
  return out;
}

std::string ok_reply(std::string_view message) {
  return dump(json{{"ok", true}, {"message", std::string(message)}});
}

std::string error_reply(std::string_view error) {
  return dump(json{{"ok", false}, {"error", std::string(error)}});
}

// ---- the socket ----------------------------------------------------------------------------

namespace {

#if SKEIN_LOCAL_ACCOUNTS
std::optional<gid_t> lookup_group(const std::string& name) {
  return accounts::group_gid(accounts::read_text("/etc/group"), name);
}
#else
std::optional<gid_t> lookup_group(const std::string& name) {
  group gr{};
  group* res = nullptr;
  std::vector<char> buf(16384);
  const int rc = ::getgrnam_r(name.c_str(), &gr, buf.data(), buf.size(), &res);
  if (rc != 0 || res == nullptr) return std::nullopt;
  return gr.gr_gid;
}
#endif

const char* op_name(OpKind k) {
  return core::name_of(kOpKindNames, k).data();
}

}  // namespace

// Clocks: the socket's deadlines (idle eviction, reply timeouts) stay on std::chrono::
// steady_clock, because they are compared with and armed on asio::steady_timer, whose clock it
// is (CLOCK_MONOTONIC on Linux, the same clock as rt::mono_ns). Converting each to and from
// rt::mono_ns would add casts and no shared meaning: no other thread reads these times.
struct ControlSocket::Impl {
  struct Session : std::enable_shared_from_this<Session> {
    explicit Session(asio::io_context& io, std::size_t max_line) : sock(io), buf(max_line) {}
    local_stream::socket sock;
    asio::streambuf buf;
    std::string out;
    uid_t uid = 0;
    bool busy = false;  // a request in flight to the loop: never evicted (a stuck write is)
    std::chrono::steady_clock::time_point last_active = std::chrono::steady_clock::now();
  };
  // Socket-thread writers, any-thread readers (counters()); one per ControlCounter.
  using AtomicCounters = std::array<std::atomic<std::uint64_t>, kControlCounterCount>;
  void bump(ControlCounter c) noexcept {
    count[static_cast<std::size_t>(c)].fetch_add(1, std::memory_order_relaxed);
  }
  struct Pending {
    std::shared_ptr<Session> session;  // keeps the connection open while the loop decides
    std::chrono::steady_clock::time_point deadline;
    OpKind kind;
  };

  Impl(ControlSocketOptions o, rt::SpscRing<OpRequest>& tl, rt::SpscRing<OpReply>& fl,
       StatusProvider s, Reloader r, PreflightProvider pf)
      : opt(std::move(o)),
        to_loop(tl),
        from_loop(fl),
        status(std::move(s)),
        reloader(std::move(r)),
        preflight(std::move(pf)),
        acceptor(io),
        timer(io) {}

  ControlSocketOptions opt;
  rt::SpscRing<OpRequest>& to_loop;
  rt::SpscRing<OpReply>& from_loop;
  StatusProvider status;
  Reloader reloader;
  PreflightProvider preflight;
  asio::io_context io;
  local_stream::acceptor acceptor;
  asio::steady_timer timer;
  std::thread thread;
  bool running = false;
  std::optional<gid_t> group_gid;
  uid_t self_uid = ::getuid();
  std::uint64_t next_id = 1;
  std::uint64_t timer_gen = 0;
  std::map<std::uint64_t, Pending> pending;
  // lab_scan requests whose sweep runs on FleetIo's thread; the reply is picked up by poll().
  struct ScanWait {
    std::mutex mu;
    bool ready = false;
    json reply;
  };
  LabScanner lab_scanner;
  std::list<std::pair<std::shared_ptr<Session>, std::shared_ptr<ScanWait>>> scans;
  bool handle_lab_scan(const std::shared_ptr<Session>& s, const std::string& line);
  std::list<std::weak_ptr<Session>> sessions;
  AtomicCounters count{};

  ControlCounters counters() const noexcept {
    ControlCounters c;
    for (std::size_t i = 0; i < kControlCounterCount; ++i)
      c.value[i] = count[i].load(std::memory_order_relaxed);
    return c;
  }
  bool evict_one_idle();

  void start();
  void stop();
  void do_accept();
  void on_accept(const std::shared_ptr<Session>& s);
  void do_read(const std::shared_ptr<Session>& s);
  void handle_line(const std::shared_ptr<Session>& s, std::string line);
  void send(const std::shared_ptr<Session>& s, std::string reply, bool then_close);
  void arm_timer(std::chrono::milliseconds after);
  void poll();
};

void ControlSocket::Impl::start() {
  namespace fs = std::filesystem;
  if (running) return;
  const std::string& path = opt.path;
  if (path.empty()) throw std::runtime_error("control socket: control_socket.path is empty");
  if (path.size() >= sizeof(sockaddr_un::sun_path))
    throw std::runtime_error("control socket '" + path + "': path longer than " +
                             std::to_string(sizeof(sockaddr_un::sun_path) - 1) + " bytes");
  if (!opt.group.empty()) {
    group_gid = lookup_group(opt.group);
    if (!group_gid)
      throw std::runtime_error("control socket: control_socket.group '" + opt.group +
                               "' is not a known group");
  }
  const fs::path parent = fs::path(path).parent_path();
  std::error_code ec;
  if (!parent.empty()) {
    fs::create_directories(parent, ec);
    if (ec)
      throw std::runtime_error("control socket: cannot create directory '" + parent.string() +
                               "': " + ec.message());
  }
  struct stat st {};
  if (::lstat(path.c_str(), &st) == 0) {
    if (!S_ISSOCK(st.st_mode))
      throw std::runtime_error("control socket '" + path + "': exists and is not a socket");
    local_stream::socket probe(io);
    boost::system::error_code pec;
    probe.connect(local_stream::endpoint(path), pec);
    if (!pec)
      throw std::runtime_error("control socket '" + path +
                               "': another process is listening there (is skeind running?)");
    if (::unlink(path.c_str()) != 0)
      throw std::runtime_error("control socket '" + path +
                               "': cannot remove stale socket: " + std::strerror(errno));
  }
  boost::system::error_code bec;
  acceptor.open(local_stream(), bec);
  if (!bec) acceptor.bind(local_stream::endpoint(path), bec);
  if (!bec) acceptor.listen(asio::socket_base::max_listen_connections, bec);
  if (bec) {
    acceptor.close();
    throw std::runtime_error("control socket '" + path + "': " + bec.message());
  }
  if (::chmod(path.c_str(), 0660) != 0) {
    const int e = errno;
    acceptor.close();
    ::unlink(path.c_str());
    throw std::runtime_error("control socket '" + path + "': chmod 0660: " + std::strerror(e));
  }
  if (group_gid && ::chown(path.c_str(), static_cast<uid_t>(-1), *group_gid) != 0) {
    const int e = errno;
    acceptor.close();
    ::unlink(path.c_str());
    throw std::runtime_error("control socket '" + path + "': chgrp " + opt.group + ": " +
                             std::strerror(e));
  }
  // Log (and so build spdlog's registry) before the socket thread exists: its first use of
  // spdlog must not race with the registry's construction (seen by TSan).
  spdlog::info("control socket listening on {}", path);
  running = true;
  do_accept();
  arm_timer(opt.poll_interval);
  thread = std::thread([this] {
    try {
      io.run();
    } catch (const std::exception& e) {
      spdlog::error("control socket: thread stopped: {}", e.what());
    }
  });
  rt::set_thread_name(thread.native_handle(), "skein-ctl");
}

void ControlSocket::Impl::stop() {
  if (!running) return;
  asio::post(io, [this] {
    boost::system::error_code ec;
    acceptor.close(ec);
    timer.cancel();
    ++timer_gen;
    for (auto& w : sessions)
      if (auto s = w.lock()) s->sock.close(ec);
    sessions.clear();
    pending.clear();
    OpReply rep;  // replies that came back after the last poll: free their released configs
    while (from_loop.pop(rep)) delete rep.release;
  });
  thread.join();
  running = false;
  ::unlink(opt.path.c_str());
}

void ControlSocket::Impl::do_accept() {
  auto s = std::make_shared<Session>(io, opt.max_line);
  acceptor.async_accept(s->sock, [this, s](const boost::system::error_code& ec) {
    if (ec == asio::error::operation_aborted || !acceptor.is_open()) return;
    if (!ec) on_accept(s);
    do_accept();
  });
}

void ControlSocket::Impl::on_accept(const std::shared_ptr<Session>& s) {
  sessions.remove_if([](const std::weak_ptr<Session>& w) { return w.expired(); });
  ucred cred{};
  socklen_t len = sizeof(cred);
  if (::getsockopt(s->sock.native_handle(), SOL_SOCKET, SO_PEERCRED, &cred, &len) != 0) {
    send(s, error_reply(std::string("cannot read peer credentials: ") + std::strerror(errno)),
         true);
    return;
  }
  s->uid = cred.uid;
  const std::vector<gid_t> sup = group_gid ? groups_of(cred.uid, cred.gid) : std::vector<gid_t>{};
  if (!peer_allowed(cred.uid, cred.gid, sup, self_uid, group_gid)) {
    const std::string who =
        group_gid ? "root or in group " + opt.group
                  : "root or the daemon's user (uid " + std::to_string(self_uid) + ")";
    spdlog::warn("control socket: refused uid {} pid {}", cred.uid, cred.pid);
    bump(ControlCounter::permission_denied);
    send(s, error_reply("permission denied: uid " + std::to_string(cred.uid) + " is not " + who),
         true);
    return;
  }
  if (sessions.size() >= opt.max_clients && !evict_one_idle()) {
    bump(ControlCounter::too_many_clients);
    send(s, error_reply("too many clients (max " + std::to_string(opt.max_clients) + ")"), true);
    return;
  }
  sessions.push_back(s);
  do_read(s);
}

// Closes the connection idle longest (no request in flight, no line read or reply written for
// evict_idle_after), if any. A client that never reads its replies stalls its write and so
// becomes evictable too.
bool ControlSocket::Impl::evict_one_idle() {
  const auto now = std::chrono::steady_clock::now();
  auto victim = sessions.end();
  std::chrono::steady_clock::time_point oldest = now - opt.evict_idle_after;
  for (auto it = sessions.begin(); it != sessions.end(); ++it) {
    auto s = it->lock();
    if (!s || s->busy || s->last_active > oldest) continue;
    oldest = s->last_active;
    victim = it;
  }
  if (victim == sessions.end()) return false;
  if (auto s = victim->lock()) {
    boost::system::error_code ignored;
    s->sock.shutdown(asio::socket_base::shutdown_both, ignored);
    s->sock.close(ignored);
  }
  sessions.erase(victim);
  bump(ControlCounter::evicted_idle);
  return true;
}

void ControlSocket::Impl::do_read(const std::shared_ptr<Session>& s) {
  asio::async_read_until(
      s->sock, s->buf, '\n', [this, s](const boost::system::error_code& ec, std::size_t n) {
        if (ec == asio::error::not_found) {
          bump(ControlCounter::line_too_long);
          send(
              s,
              error_reply("request line too long (max " + std::to_string(opt.max_line) + " bytes)"),
              true);
          return;
        }
        if (ec) return;  // eof, reset or closed: the session ends
        std::string line(asio::buffers_begin(s->buf.data()),
                         asio::buffers_begin(s->buf.data()) + static_cast<std::ptrdiff_t>(n));
        s->buf.consume(n);
        s->last_active = std::chrono::steady_clock::now();
        bump(ControlCounter::requests);
        while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.pop_back();
        handle_line(s, std::move(line));
      });
}

// lab_scan is answered by FleetIo's sweep (seconds), not by the loop: outside parse_request's
// table. True when `line` was a lab_scan request (answered now or later).
bool ControlSocket::Impl::handle_lab_scan(const std::shared_ptr<Session>& s,
                                          const std::string& line) {
  const json j = json::parse(line, nullptr, false);
  if (!j.is_object() || !j.contains("cmd") || j["cmd"] != "lab_scan") return false;
  if (!lab_scanner) {
    send(s, error_reply("lab_scan is not available"), false);
    return true;
  }
  std::vector<std::string> subnets;
  const json list = j.value("subnets", json());
  if (!list.is_array() || list.empty() || list.size() > 64) {
    bump(ControlCounter::bad_request);
    send(s, error_reply("lab_scan: 'subnets' must be a list of 1..64 CIDR strings"), false);
    return true;
  }
  for (const json& e : list) {
    std::string why;
    if (!e.is_string() || !tello::parse_cidr(e.get<std::string>(), why)) {
      bump(ControlCounter::bad_request);
      send(s, error_reply("lab_scan: " + (why.empty() ? "a subnet is not a string" : why)), false);
      return true;
    }
    subnets.push_back(e.get<std::string>());
  }
  auto wait = std::make_shared<ScanWait>();
  s->busy = true;  // until the sweep answers
  scans.emplace_back(s, wait);
  lab_scanner(std::move(subnets), [wait](json reply) {
    std::lock_guard<std::mutex> lock(wait->mu);
    wait->reply = std::move(reply);
    wait->ready = true;
  });
  arm_timer(opt.poll_interval);
  return true;
}

void ControlSocket::Impl::handle_line(const std::shared_ptr<Session>& s, std::string line) {
  if (line.find_first_not_of(" \t") == std::string::npos) {
    bump(ControlCounter::bad_request);
    send(s, error_reply("empty request"), false);
    return;
  }
  if (handle_lab_scan(s, line)) return;
  RequestError why = RequestError::none;
  auto parsed = parse_request(line, &why);
  if (auto* err = std::get_if<std::string>(&parsed)) {
    bump(why == RequestError::malformed_json ? ControlCounter::malformed_json
         : why == RequestError::unknown_cmd  ? ControlCounter::unknown_cmd
                                             : ControlCounter::bad_request);
    send(s, error_reply(*err), false);
    return;
  }
  ParsedRequest& req = std::get<ParsedRequest>(parsed);
  std::unique_ptr<config::Config> owned;  // a reloaded config until the loop takes it
  if (req.kind == ParsedRequest::Kind::status) {
    if (!status) {
      send(s, error_reply("status is not available"), false);
      return;
    }
    try {
      json st = status();
      if (req.status.selects()) {
        if (std::string e = select_drones(st, req.status); !e.empty()) {
          bump(ControlCounter::bad_request);
          send(s, error_reply("status: " + e), false);
          return;
        }
      }
      if (st.is_object()) {
        json& c = st["counters"];
        if (!c.is_object()) c = json::object();
        for (const auto& [k, v] : counter_list(counters())) c[k] = v;
      }
      send(s, dump(json{{"ok", true}, {"status", std::move(st)}}), false);
    } catch (const std::exception& e) {
      send(s, error_reply(std::string("status failed: ") + e.what()), false);
    }
    return;
  }
  if (req.kind == ParsedRequest::Kind::preflight) {
    if (!preflight) {
      send(s, error_reply("preflight is not available"), false);
      return;
    }
    try {
      send(s, dump(json{{"ok", true}, {"preflight", preflight(false)}}), false);
    } catch (const std::exception& e) {
      send(s, error_reply(std::string("preflight failed to run: ") + e.what()), false);
    }
    return;
  }
  if (req.kind == ParsedRequest::Kind::op && req.op.kind == OpKind::start && preflight) {
    json pf;
    try {
      pf = preflight(true);
    } catch (const std::exception& e) {
      send(s, error_reply(std::string("start refused: preflight failed to run: ") + e.what()),
           false);
      return;
    }
    if (pf.is_object() && !pf.value("pass", false)) {
      const std::string failures = pf.value("failures", std::string("?"));
      spdlog::warn("control socket: uid {} start refused: preflight failed: {}", s->uid, failures);
      send(s,
           dump(json{{"ok", false},
                     {"error", "preflight failed: " + failures},
                     {"preflight", std::move(pf)}}),
           false);
      return;
    }
  }
  if (req.kind == ParsedRequest::Kind::reload) {
    if (!reloader) {
      send(s, error_reply("reload is not available"), false);
      return;
    }
    ReloadOutcome r;
    try {
      r = reloader();
    } catch (const std::exception& e) {
      send(s, error_reply(std::string("reload failed: ") + e.what()), false);
      return;
    }
    if (!r.config) {
      spdlog::warn("control socket: reload refused: {}", r.errors);
      send(s,
           error_reply("reload refused, running config kept: " +
                       (r.errors.empty() ? std::string("invalid config") : r.errors)),
           false);
      return;
    }
    owned = std::move(r.config);
    req.op.kind = OpKind::reload;
    req.op.new_config = owned.get();
  }
  req.op.id = next_id++;
  if (!to_loop.push(req.op)) {
    bump(ControlCounter::busy);
    send(s, error_reply("busy: the control loop's request queue is full"), false);
    return;  // a reloaded config is still ours: `owned` frees it
  }
  // Pushed: the loop owns the config now; it comes back in OpReply::release.
  (void)owned.release();
  spdlog::info("control socket: uid {} {} {} {}", s->uid, op_name(req.op.kind), req.op.arg,
               req.op.arg2);
  s->busy = true;  // until the loop answers or reply_timeout passes
  // A formation switch across daemons is answered when every follower daemon acked (or did not
  // within core::kAckTimeout_s): its reply may come that much later, and must not be cut short
  // by a "did not answer" that hides the loop's real answer.
  const auto wait =
      req.op.kind == OpKind::formation
          ? opt.reply_timeout +
                std::chrono::milliseconds(static_cast<long>(1000 * (core::kAckTimeout_s + 1.0)))
          : opt.reply_timeout;
  pending[req.op.id] = Pending{s, std::chrono::steady_clock::now() + wait, req.op.kind};
  arm_timer(opt.poll_interval);
}

void ControlSocket::Impl::send(const std::shared_ptr<Session>& s, std::string reply,
                               bool then_close) {
  s->out = std::move(reply);
  s->out += '\n';
  s->busy = false;  // the loop answered (or timed out): the request is no longer in flight
  asio::async_write(s->sock, asio::buffer(s->out),
                    [this, s, then_close](const boost::system::error_code& ec, std::size_t) {
                      s->last_active = std::chrono::steady_clock::now();
                      boost::system::error_code ignored;
                      if (ec || then_close) {
                        s->sock.shutdown(asio::socket_base::shutdown_both, ignored);
                        s->sock.close(ignored);
                        return;
                      }
                      do_read(s);
                    });
}

void ControlSocket::Impl::arm_timer(std::chrono::milliseconds after) {
  const std::uint64_t gen = ++timer_gen;
  timer.expires_after(after);
  timer.async_wait([this, gen](const boost::system::error_code& ec) {
    if (ec == asio::error::operation_aborted || gen != timer_gen) return;
    poll();
    // Idle: poll slowly (late replies only need their release freed).
    arm_timer(pending.empty() && scans.empty() ? std::chrono::milliseconds(50) : opt.poll_interval);
  });
}

void ControlSocket::Impl::poll() {
  for (auto it = scans.begin(); it != scans.end();) {
    json reply;
    {
      std::lock_guard<std::mutex> lock(it->second->mu);
      if (!it->second->ready) {
        ++it;
        continue;
      }
      reply = std::move(it->second->reply);
    }
    if (it->first->sock.is_open()) send(it->first, dump(reply), false);
    it = scans.erase(it);
  }
  OpReply rep;
  while (from_loop.pop(rep)) {
    delete rep.release;  // a config the loop is done with (ours to free)
    auto it = pending.find(rep.id);
    if (it == pending.end()) continue;  // timed out already
    const std::string reason(rep.reason, ::strnlen(rep.reason, sizeof(rep.reason)));
    if (const auto& s = it->second.session; s->sock.is_open()) {
      if (rep.accepted)
        send(
            s,
            ok_reply(reason.empty() ? std::string(op_name(it->second.kind)) + " accepted" : reason),
            false);
      else
        send(s, error_reply(reason.empty() ? "refused" : reason), false);
    }
    pending.erase(it);
  }
  const auto now = std::chrono::steady_clock::now();
  for (auto it = pending.begin(); it != pending.end();) {
    if (now < it->second.deadline) {
      ++it;
      continue;
    }
    bump(ControlCounter::loop_timeouts);
    if (const auto& s = it->second.session; s->sock.is_open())
      send(s,
           error_reply("control loop did not answer within " +
                       std::to_string(opt.reply_timeout.count()) + " ms"),
           false);
    it = pending.erase(it);
  }
}

ControlSocket::ControlSocket(ControlSocketOptions options, rt::SpscRing<OpRequest>& to_loop,
                             rt::SpscRing<OpReply>& from_loop, StatusProvider status,
                             Reloader reloader, PreflightProvider preflight)
    : impl_(std::make_unique<Impl>(std::move(options), to_loop, from_loop, std::move(status),
                                   std::move(reloader), std::move(preflight))) {}

ControlSocket::~ControlSocket() {
  stop();
}

void ControlSocket::start() {
  impl_->start();
}
void ControlSocket::stop() {
  impl_->stop();
}
void ControlSocket::set_lab_scanner(LabScanner scanner) {
  impl_->lab_scanner = std::move(scanner);
}

ControlCounters ControlSocket::counters() const noexcept {
  return impl_->counters();
}

}  // namespace skein::daemon
