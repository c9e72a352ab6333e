#include "skein/daemon/ctl_client.hpp"

#include <cstdio>

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <ctime>
#include <iostream>
#include <thread>

#include "skein/config/loader.hpp"
#include "skein/daemon/preflight_report.hpp"
#include "skein/daemon/status.hpp"

namespace skein::daemon::ctl {

using nlohmann::json;

std::string socket_path(const std::string& socket, const std::string& config_file) {
  if (!socket.empty()) return socket;
  if (config_file.empty()) return kDefaultSocket;
  auto loaded = skein::config::load_config_file(config_file);
  if (loaded.ok()) return loaded.config->control_socket.path;
  // An invalid file (e.g. being edited before `reload`) still names the socket: read the key.
  try {
    YAML::Node n = YAML::LoadFile(config_file)["control_socket"]["path"];
    if (n && n.IsScalar() && !n.as<std::string>().empty()) return n.as<std::string>();
  } catch (const YAML::Exception&) {
  }
  throw Failure{kUsage, "cannot read the socket path from " + config_file + ":\n" +
                            skein::config::format_errors(loaded.errors)};
}

Connection::Connection(const std::string& path) : path_(path) {
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  if (path.size() >= sizeof(a.sun_path))
    throw Failure{kNoConnect, "cannot connect to " + path + ": path too long"};
  std::memcpy(a.sun_path, path.data(), path.size());
  fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw Failure{kNoConnect, std::string("socket: ") + std::strerror(errno)};
  if (::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    const int e = errno;
    ::close(fd_);
    throw Failure{kNoConnect, "cannot connect to " + path + ": " + std::strerror(e)};
  }
}

Connection::~Connection() {
  ::close(fd_);
}

std::string Connection::request(const json& req) {
  std::string line = req.dump() + "\n";
  for (std::size_t off = 0; off < line.size();) {
    const ssize_t n = ::send(fd_, line.data() + off, line.size() - off, MSG_NOSIGNAL);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw Failure{kNoConnect, "lost connection to " + path_ + ": " + std::strerror(errno)};
    }
    off += static_cast<std::size_t>(n);
  }
  for (;;) {
    if (auto p = buf_.find('\n'); p != std::string::npos) {
      std::string reply = buf_.substr(0, p);
      buf_.erase(0, p + 1);
      return reply;
    }
    pollfd pf{fd_, POLLIN, 0};
    const int pr = ::poll(&pf, 1, 10000);
    if (pr < 0 && errno == EINTR) continue;
    if (pr == 0) throw Failure{kNoConnect, "no reply from skeind at " + path_ + " within 10 s"};
    char tmp[4096];
    const ssize_t n = ::recv(fd_, tmp, sizeof tmp, 0);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0)
      throw Failure{kNoConnect, "skeind closed the connection at " + path_ +
                                    (n < 0 ? std::string(": ") + std::strerror(errno) : "")};
    if (buf_.size() > (1u << 24)) throw Failure{kNoConnect, "reply from skeind too long"};
    buf_.append(tmp, static_cast<std::size_t>(n));
  }
}

namespace {

json parse_reply(const std::string& line) {
  json r = json::parse(line, nullptr, false);
  if (r.is_discarded() || !r.is_object() || !r.contains("ok") || !r["ok"].is_boolean())
    throw Failure{kNoConnect, "malformed reply from skeind: " + line};
  return r;
}

std::string reply_error(const json& r) {
  auto it = r.find("error");
  return it != r.end() && it->is_string() ? it->get<std::string>() : r.dump();
}

}  // namespace

int run_one(Connection& c, const json& req, bool raw) {
  const std::string line = c.request(req);
  const json r = parse_reply(line);
  // A preflight reply is accepted, but its exit code is its verdict.
  const auto pf = r.find("preflight");
  const bool failed_preflight = pf != r.end() && pf->is_object() && !pf->value("pass", false);
  if (raw) {
    std::cout << line << "\n";
    return r["ok"].get<bool>() && !failed_preflight ? kAccepted : kRefused;
  }
  if (!r["ok"].get<bool>()) {
    std::cerr << "skeinctl: refused: " << reply_error(r) << "\n";
    if (failed_preflight) std::cerr << format_preflight_table(*pf, true);
    return kRefused;
  }
  if (pf != r.end()) {
    std::cout << format_preflight_table(*pf);
    return failed_preflight ? kRefused : kAccepted;
  }
  if (auto st = r.find("status"); st != r.end()) {
    std::cout << skein::daemon::format_status_table(*st);
  } else if (auto m = r.find("message"); m != r.end() && m->is_string()) {
    std::cout << m->get<std::string>() << "\n";
  }
  return kAccepted;
}

json status_request(const std::vector<std::string>& drones, std::size_t offset, std::size_t limit) {
  json req = {{"cmd", "status"}};
  std::string list;
  for (const std::string& d : drones) list += (list.empty() ? "" : ",") + d;
  if (!drones.empty()) req["drones"] = list;
  if (offset != 0) req["offset"] = offset;
  if (limit != 0) req["limit"] = limit;
  return req;
}

int watch(Connection& c, const json& req, bool raw, double interval_s) {
  const auto period = std::chrono::duration<double>(interval_s);
  for (;;) {
    const std::string line = c.request(req);
    const json r = parse_reply(line);
    std::string body;
    if (raw)
      body = line + "\n";
    else if (!r["ok"].get<bool>())
      body = "refused: " + reply_error(r) + "\n";
    else
      body = skein::daemon::format_status_table(r.value("status", json::object()));
    const std::time_t now = std::time(nullptr);
    char stamp[32];
    std::strftime(stamp, sizeof stamp, "%H:%M:%S", std::localtime(&now));
    std::cout << "\033[H\033[2J"
              << "skeinctl status --watch (every " << interval_s << " s)  " << stamp << "\n\n"
              << body << std::flush;
    std::this_thread::sleep_for(period);
  }
}

namespace {
void print_fits(const json& id) {
  std::printf("%-10s %-4s %10s %10s %8s %8s %8s %7s\n", "drone", "axis", "k", "k_neg", "tau_s",
              "delay_s", "rms", "samples");
  for (const json& f : id.value("results", json::array())) {
    if (!f.value("ok", false)) {
      std::printf("%-10s %-4s  failed: %s\n", f.value("drone", "").c_str(),
                  f.value("axis", "").c_str(), f.value("error", "").c_str());
      continue;
    }
    std::printf("%-10s %-4s %10.5f %10.5f %8.3f %8.4f %8.4f %7d\n", f.value("drone", "").c_str(),
                f.value("axis", "").c_str(), f.value("k", 0.0), f.value("k_neg", 0.0),
                f.value("tau_s", 0.0), f.value("delay_s", 0.0), f.value("rms", 0.0),
                f.value("samples", 0));
    std::printf("%-10s %-4s %10.5f %10.5f %8.3f %8.4f   (standard errors)\n", "", "",
                f.value("k_sd", 0.0), f.value("k_neg_sd", 0.0), f.value("tau_sd", 0.0),
                f.value("delay_sd", 0.0));
  }
  if (auto w = id.find("written"); w != id.end() && w->is_string())
    std::printf("written: %s (skeinctl reload flies with it)\n", w->get<std::string>().c_str());
  if (auto e = id.find("error"); e != id.end() && e->is_string())
    std::printf("note: %s\n", e->get<std::string>().c_str());
}
}  // namespace

int identify(Connection& c, const json& req, bool raw, double timeout_s) {
  const json first = parse_reply(c.request(req));
  if (!first["ok"].get<bool>()) {
    std::cerr << "skeinctl: refused: " << reply_error(first) << "\n";
    return kRefused;
  }
  if (!raw && first.contains("message")) std::cout << first["message"].get<std::string>() << "\n";
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  bool seen_flying = false;
  int last_segment = -1;
  while (std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(250));
    const json r = parse_reply(c.request({{"cmd", "status"}}));
    if (!r["ok"].get<bool>()) continue;
    const json st = r.value("status", json::object());
    const json flight = st.value("identify_flight", json::object());
    const json id = st.value("identify", json::object());
    const std::string state = id.value("state", "idle");
    if (flight.value("flying", false)) {
      seen_flying = true;
      const int seg = flight.value("segment", 0);
      if (!raw && seg != last_segment)
        std::cout << "segment " << seg + 1 << " of " << flight.value("segments", 0) << "\n"
                  << std::flush;
      last_segment = seg;
      continue;
    }
    if (state == "fitting" || (!seen_flying && state == "idle")) continue;
    if (state == "done" || state == "failed") {
      if (raw)
        std::cout << id.dump() << "\n";
      else
        print_fits(id);
      return state == "done" ? kAccepted : kRefused;
    }
    if (seen_flying && state == "idle") {
      std::cerr << "skeinctl: the identification flight stopped before it ended (see the "
                   "flight log's events)\n";
      return kRefused;
    }
  }
  std::cerr << "skeinctl: no identification result within " << timeout_s << " s\n";
  return kNoConnect;
}

}  // namespace skein::daemon::ctl
