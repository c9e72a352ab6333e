// skeinctl: the operator's command line for skeind, over its control socket (JSON lines; see
// include/skein/daemon/control_socket.hpp).
//   skeinctl [--socket P] [--config FILE] [--json] COMMAND
// Exit codes: 0 accepted, 1 refused by the daemon, 2 usage error, 3 cannot connect / no reply.
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <CLI/CLI.hpp>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <ctime>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>

#include "skein/config/loader.hpp"
#include "skein/daemon/status.hpp"

using nlohmann::json;

namespace {

constexpr int kAccepted = 0, kRefused = 1, kUsage = 2, kNoConnect = 3;
constexpr const char* kDefaultSocket = "/run/skein/skeind.sock";

struct Failure {
  int code;
  std::string message;
};

// The socket path: --socket, else the config's control_socket.path, else the default.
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

class Connection {
 public:
  explicit Connection(const std::string& path) : path_(path) {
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
  ~Connection() { ::close(fd_); }
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  /// Sends one request line and returns the reply line. The daemon answers within its own
  /// 2 s loop timeout; 10 s here only guards against a wedged daemon.
  std::string request(const json& req) {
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

 private:
  std::string path_;
  int fd_ = -1;
  std::string buf_;
};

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

// One request: prints the outcome and returns the exit code.
int run_one(Connection& c, const json& req, bool raw) {
  const std::string line = c.request(req);
  const json r = parse_reply(line);
  if (raw) {
    std::cout << line << "\n";
    return r["ok"].get<bool>() ? kAccepted : kRefused;
  }
  if (!r["ok"].get<bool>()) {
    std::cerr << "skeinctl: refused: " << reply_error(r) << "\n";
    return kRefused;
  }
  if (auto st = r.find("status"); st != r.end()) {
    std::cout << skein::daemon::format_status_table(*st);
  } else if (auto m = r.find("message"); m != r.end() && m->is_string()) {
    std::cout << m->get<std::string>() << "\n";
  }
  return kAccepted;
}

int watch(Connection& c, bool raw, double interval_s) {
  const auto period = std::chrono::duration<double>(interval_s);
  for (;;) {
    const std::string line = c.request({{"cmd", "status"}});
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

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "skeinctl: operate the Skein flight daemon (skeind) over its control socket.\n"
      "Exit codes: 0 accepted, 1 refused by the daemon, 2 usage error, 3 cannot connect."};
  std::string socket, config_file;
  bool raw = false;
  app.add_option(
      "--socket", socket,
      "control socket path (default: from --config, else " + std::string(kDefaultSocket) + ")");
  app.add_option("--config", config_file, "skeind's config file (its control_socket.path is used)");
  app.add_flag("--json", raw, "print the daemon's raw JSON reply");
  app.require_subcommand(1);

  bool watch_flag = false;
  double interval = 1.0;
  auto* st = app.add_subcommand("status", "show fleet, loop and drone status");
  st->add_flag("--watch", watch_flag, "redraw live until interrupted");
  st->add_option("--interval", interval, "seconds between redraws (--watch)")
      ->check(CLI::Range(0.05, 3600.0));

  std::string formation, trajectory;
  auto* start = app.add_subcommand("start", "take off and fly the mission");
  start->add_option("--formation", formation, "formation name (default from the config)");
  start->add_option("--trajectory", trajectory, "trajectory name (default from the config)");
  auto* stop = app.add_subcommand("stop", "end the mission: land all and idle");
  std::string name;
  auto* form = app.add_subcommand("formation", "switch formation while flying");
  form->add_option("NAME", name, "formation name")->required();
  auto* traj = app.add_subcommand("trajectory", "switch the leader's trajectory");
  traj->add_option("NAME", name, "trajectory name")->required();
  auto* hold = app.add_subcommand("hold", "every drone holds its position");
  std::string drone;
  auto* land = app.add_subcommand("land", "land one drone, or all");
  land->add_option("DRONE", drone, "drone name (default: all)");
  bool yes = false;
  auto* emergency = app.add_subcommand("emergency", "MOTORS OFF on every drone (they fall)");
  emergency->add_flag("--yes", yes, "confirm: cut the motors now");
  auto* reload = app.add_subcommand("reload", "re-read and validate the config file");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : kUsage;
  }
  if (!watch_flag && st->count("--interval") > 0) {
    std::cerr << "skeinctl: --interval needs --watch\n";
    return kUsage;
  }
  if (!std::isfinite(interval)) return kUsage;

  json req;
  if (app.got_subcommand(st)) {
    req = {{"cmd", "status"}};
  } else if (app.got_subcommand(start)) {
    req = {{"cmd", "start"}};
    if (!formation.empty()) req["formation"] = formation;
    if (!trajectory.empty()) req["trajectory"] = trajectory;
  } else if (app.got_subcommand(stop)) {
    req = {{"cmd", "stop"}};
  } else if (app.got_subcommand(form)) {
    req = {{"cmd", "formation"}, {"name", name}};
  } else if (app.got_subcommand(traj)) {
    req = {{"cmd", "trajectory"}, {"name", name}};
  } else if (app.got_subcommand(hold)) {
    req = {{"cmd", "hold"}};
  } else if (app.got_subcommand(land)) {
    req = {{"cmd", "land"}};
    if (!drone.empty()) req["drone"] = drone;
  } else if (app.got_subcommand(emergency)) {
    if (!yes) {
      std::cerr << "skeinctl: emergency cuts the motors of every drone (they fall).\n"
                   "          Repeat with --yes to do it: skeinctl emergency --yes\n";
      return kUsage;
    }
    req = {{"cmd", "emergency"}, {"confirm", true}};
  } else if (app.got_subcommand(reload)) {
    req = {{"cmd", "reload"}};
  } else {
    std::cerr << app.help();
    return kUsage;
  }

  try {
    const std::string path = socket_path(socket, config_file);
    Connection c(path);
    if (app.got_subcommand(st) && watch_flag) return watch(c, raw, interval);
    return run_one(c, req, raw);
  } catch (const Failure& f) {
    std::cerr << "skeinctl: " << f.message << "\n";
    return f.code;
  } catch (const std::exception& e) {
    std::cerr << "skeinctl: " << e.what() << "\n";
    return kNoConnect;
  }
}
