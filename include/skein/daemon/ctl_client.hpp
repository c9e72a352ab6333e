// skeinctl's client side of skeind's control socket (JSON lines; see control_socket.hpp): the
// socket path from the command line or the config, one connection, one request and its reply
// printed as skeinctl prints it, and the live status view. Errors are thrown as ctl::Failure
// with skeinctl's exit code. Not control-loop safe (blocking I/O).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace skein::daemon::ctl {

/// skeinctl's exit codes.
inline constexpr int kAccepted = 0, kRefused = 1, kUsage = 2, kNoConnect = 3;
inline constexpr const char* kDefaultSocket = "/run/skein/skeind.sock";

struct Failure {
  int code;
  std::string message;
};

/// The socket path: --socket, else the config's control_socket.path, else the default.
std::string socket_path(const std::string& socket, const std::string& config_file);

class Connection {
 public:
  /// Connects (throws Failure{kNoConnect, why}).
  explicit Connection(const std::string& path);
  ~Connection();
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  /// Sends one request line and returns the reply line. The daemon answers within its own
  /// 2 s loop timeout; 10 s here only guards against a wedged daemon.
  std::string request(const nlohmann::json& req);

 private:
  std::string path_;
  int fd_ = -1;
  std::string buf_;
};

/// One request: prints the outcome (stdout; a refusal on stderr) and returns the exit code.
/// `raw`: the daemon's JSON reply as it came. A preflight reply prints its table and exits 1
/// when a check fails; a start refused by preflight also prints the failed checks' table.
int run_one(Connection& c, const nlohmann::json& req, bool raw);

/// `skeinctl status [--drone NAME]... [--offset K] [--limit N]`: the request
/// ({"cmd":"status"} plus "drones" as a comma list, "offset", "limit" when given; names may
/// themselves be comma lists). The daemon checks the names and the page (daemon/status.hpp).
nlohmann::json status_request(const std::vector<std::string>& drones, std::size_t offset,
                              std::size_t limit);

/// `status --watch`: sends `req` (a status request) and redraws the reply every interval_s until
/// interrupted.
int watch(Connection& c, const nlohmann::json& req, bool raw, double interval_s);

/// `skeinctl identify`: sends `req` (cmd identify), then follows the status until the flight is
/// flown and fitted (or `timeout_s` passes), and prints the fits (k, tau, d with standard
/// errors per drone and axis) and where the calibration was written. Exit: 0 every fit ok,
/// 1 refused or a fit failed, 3 no reply / timeout.
int identify(Connection& c, const nlohmann::json& req, bool raw, double timeout_s);

}  // namespace skein::daemon::ctl
