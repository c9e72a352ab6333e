#include "skein/daemon/daemon.hpp"
#include "skein/daemon/lab_tools.hpp"
#include "skein/tello/cidr.hpp"

#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <sys/signalfd.h>
#include <unistd.h>

#include <spdlog/spdlog.h>

#include <chrono>
#include <memory>
#include <optional>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "skein/config/loader.hpp"
#include "skein/daemon/control_loop.hpp"
#include "skein/daemon/control_socket.hpp"
#include "skein/daemon/fleet_status.hpp"
#include "skein/daemon/flight_log.hpp"
#include "skein/daemon/flight_stack.hpp"
#include "skein/daemon/preflight_report.hpp"
#include "skein/daemon/service.hpp"
#include "skein/rt/clock.hpp"

namespace skein::daemon {

namespace {

/// Loads, validates, applies the command-line overrides and resolves generated formations.
/// Errors as text (never throws).
std::optional<config::Config> load(const DaemonOptions& o, std::string& errors) {
  config::LoadResult lr = config::load_config_file(o.config_path);
  if (!lr.ok()) {
    errors = config::format_errors(lr.errors);
    return std::nullopt;
  }
  config::Config cfg = std::move(*lr.config);
  if (!cfg.control.calibration_status.empty())
    spdlog::info("calibration: {}", cfg.control.calibration_status);
  if (!o.socket_path.empty()) cfg.control_socket.path = o.socket_path;
  if (!o.log_dir.empty()) cfg.flight_log.directory = o.log_dir;
  try {
    resolve_generated_formations(cfg);
  } catch (const std::exception& e) {
    errors = o.config_path + ": " + e.what() + "\n";
    return std::nullopt;
  }
  return cfg;
}

bool all_down(const FleetStatus& st) {
  for (std::size_t i = 0; i < st.size(); ++i) {
    const DroneView v = st.drone(i);
    if (static_cast<core::FlightStatus>(v.flight) != core::FlightStatus::landed &&
        static_cast<core::LinkState>(v.link) != core::LinkState::lost)
      return false;
  }
  return true;
}

/// The main thread's duties while skeind runs: the signals (from the signalfd), the loop's
/// replies to local requests, the systemd watchdog and STATUS=, the flights of the flight log
/// (open when the fleet leaves idle, closed when it is idle again), and the shutdown.
class MainThread {
 public:
  MainThread(const DaemonOptions& options, FlightStack& stack, const Reloader& reloader, int sfd)
      : options_(options), stack_(stack), reloader_(reloader), sfd_(sfd) {
    if (auto iv = service::watchdog_interval()) wd_ = service::Watchdog::for_interval(*iv);
  }

  /// Until SIGTERM/SIGINT and every drone down (or shutdown_timeout_s).
  void run() {
    for (;;) {
      pollfd p{sfd_, POLLIN, 0};
      ::poll(&p, 1, 50);
      signalfd_siginfo si;
      while (::read(sfd_, &si, sizeof si) == static_cast<ssize_t>(sizeof si))
        on_signal(static_cast<int>(si.ssi_signo));
      drain_local_replies();
      const std::int64_t now = rt::mono_ns();
      if (wd_ && wd_->update(stack_.loop().heartbeat(), std::chrono::nanoseconds(now)))
        service::watchdog();

      const FleetView f = stack_.status().fleet();
      track_fleet(f);
      if (shutting_down_) {
        if (f.tick > 0 && all_down(stack_.status())) return;
        if (now > shutdown_deadline_) {
          spdlog::error("skeind: drones still airborne after {} s; exiting anyway",
                        options_.shutdown_timeout_s);
          return;
        }
      }
    }
  }

  bool flight_open() const noexcept { return flight_open_; }

 private:
  void on_signal(int sig) {
    ControlLoop& loop = stack_.loop();
    if (sig == SIGTERM || sig == SIGINT) {
      if (!shutting_down_) {
        spdlog::info("skeind: signal {}: landing every drone, then exiting", sig);
        service::stopping();
        shutting_down_ = true;
        shutdown_deadline_ =
            rt::mono_ns() + static_cast<std::int64_t>(options_.shutdown_timeout_s * 1e9);
        OpRequest r;
        r.id = ControlLoop::kLocalBit | ++local_id_;
        r.kind = OpKind::land;
        if (!loop.push_local(r)) spdlog::error("skeind: could not queue the land request");
      }
    } else if (sig == SIGHUP) {
      service::reloading();
      ReloadOutcome o = reloader_();
      if (!o.config) {
        spdlog::error("skeind: reload refused, running config kept:\n{}", o.errors);
      } else {
        OpRequest r;
        r.id = ControlLoop::kLocalBit | ++local_id_;
        r.kind = OpKind::reload;
        r.new_config = o.config.get();
        if (loop.push_local(r))
          o.config.release();  // the loop owns it now; it comes back in OpReply::release
        else
          spdlog::error("skeind: reload queue full");
      }
      service::ready();
    } else if (sig == SIGUSR1) {
      if (options_.allow_debug_stall) {
        spdlog::warn("skeind: debug stall: the control loop sleeps 3 s");
        loop.request_stall(3000);
      } else {
        spdlog::info("skeind: SIGUSR1 ignored (no --debug-allow-stall)");
      }
    }
  }

  void drain_local_replies() {
    OpReply rep;
    while (stack_.loop().pop_local_reply(rep)) {
      if (rep.accepted)
        spdlog::info("skeind: {}", rep.reason);
      else
        spdlog::warn("skeind: refused: {}", rep.reason);
      delete rep.release;
    }
  }

  void track_fleet(const FleetView& f) {
    if (f.tick == 0 || f.state == last_state_) return;
    const auto st = static_cast<core::FleetState>(f.state);
    const auto prev = static_cast<core::FleetState>(last_state_);
    last_state_ = f.state;
    service::status(std::string("fleet ") + core::to_string(st) + ", formation " + f.formation +
                    ", trajectory " + f.trajectory);
    spdlog::info("fleet: {} -> {}", core::to_string(prev), core::to_string(st));
    if (st != core::FleetState::idle && !flight_open_) {
      if (auto dir = stack_.logger().begin_flight()) spdlog::info("flight log: {}", *dir);
      flight_open_ = true;
    } else if (st == core::FleetState::idle && flight_open_) {
      stack_.logger().end_flight();
      flight_open_ = false;
    }
  }

  const DaemonOptions& options_;
  FlightStack& stack_;
  const Reloader& reloader_;
  const int sfd_;
  std::optional<service::Watchdog> wd_;
  bool shutting_down_ = false;
  std::int64_t shutdown_deadline_ = 0;
  std::uint64_t local_id_ = 0;
  std::uint8_t last_state_ = static_cast<std::uint8_t>(core::FleetState::idle);
  bool flight_open_ = false;
};

}  // namespace

int check_config(const std::string& path, std::ostream& out, std::ostream& err) {
  DaemonOptions o;
  o.config_path = path;
  std::string errors;
  const auto cfg = load(o, errors);
  if (!cfg) {
    err << errors;
    return 1;
  }
  out << path << ": ok (" << cfg->drones.size() << " drones, leader " << cfg->leader << ", "
      << cfg->formations.size() << " formations, " << cfg->trajectories.size()
      << " trajectories)\n";
  return 0;
}

int run_daemon(const DaemonOptions& options) {
  // Every thread created from here on inherits the mask: only the main thread's signalfd sees them.
  sigset_t mask;
  sigemptyset(&mask);
  for (int s : {SIGTERM, SIGINT, SIGHUP, SIGUSR1}) sigaddset(&mask, s);
  pthread_sigmask(SIG_BLOCK, &mask, nullptr);
  const int sfd = signalfd(-1, &mask, SFD_CLOEXEC | SFD_NONBLOCK);
  if (sfd < 0) {
    spdlog::error("signalfd failed");
    return 1;
  }

  service::setup_logging();
  std::string errors;
  auto loaded = load(options, errors);
  if (!loaded) {
    spdlog::error("invalid config {}:\n{}", options.config_path, errors);
    ::close(sfd);
    return 1;
  }
  const config::Config cfg = std::move(*loaded);
  const std::size_t n = cfg.drones.size();

  try {
    FlightStack stack(cfg);
    StatusProvider provider = [&stack] { return stack.status_json(); };
    Reloader reloader = [options, &stack] {
      ReloadOutcome out;
      std::string errs;
      auto c = load(options, errs);
      if (!c) {
        out.errors = errs;
      } else {
        out.config = std::make_unique<config::Config>(std::move(*c));
        stack.fleet().rediscover();  // drones named by serial: sweep again (they may have moved)
      }
      return out;
    };
    ControlSocketOptions so;
    so.path = cfg.control_socket.path;
    so.group = cfg.control_socket.group;
    // Preflight runs on the control socket's thread. With the fleet on the ground it runs on
    // the settled checks (a state stream that just started is given up to preflight.settle_s,
    // the socket's other clients waiting meanwhile: nothing flies); before a `start` only then
    // (else the loop decides). With the fleet airborne `preflight` answers at once, never
    // holding up a `land` or `emergency` behind it.
    PreflightProvider preflight = [&stack](bool for_start) -> nlohmann::json {
      const auto st = static_cast<core::FleetState>(stack.status().fleet().state);
      const bool on_ground = st == core::FleetState::idle || st == core::FleetState::landed;
      if (!on_ground) return for_start ? nullptr : preflight_json(stack.preflight());
      return preflight_json(stack.preflight_settled());
    };
    ControlSocket sock(so, stack.requests(), stack.replies(), provider, reloader, preflight);
    sock.set_lab_scanner(
        [&stack](std::vector<std::string> subnets, std::function<void(nlohmann::json)> done) {
          std::vector<std::uint32_t> hosts;
          for (const std::string& c : subnets) {
            std::string why;
            if (const auto s = tello::parse_cidr(c, why)) {
              const auto h = tello::subnet_hosts(*s);
              hosts.insert(hosts.end(), h.begin(), h.end());
            }
          }
          const bool started =
              stack.fleet().scan(std::move(hosts), [done](std::vector<tello::SweptDrone> found) {
                done({{"ok", true}, {"drones", ctl::scan_to_json(found)}});
              });
          if (!started) done({{"ok", false}, {"error", "the Tello I/O is not running"}});
        });

    stack.start_io();
    sock.start();
    stack.start_loop();
    std::unique_ptr<Sidecar> sidecar = options.sidecar ? options.sidecar(stack) : nullptr;
    spdlog::info("skeind: {} drones, mocap {} at {}, control socket {}", n,
                 cfg.mocap.protocol == config::MocapProtocol::natnet ? "natnet" : "vrpn",
                 cfg.mocap.server_ip, so.path);
    service::ready();
    service::status("fleet idle");

    MainThread main_thread(options, stack, reloader, sfd);
    main_thread.run();
    stack.stop_loop();
    OpReply rep;
    while (stack.loop().pop_local_reply(rep)) delete rep.release;
    sock.stop();
    stack.stop_io();
    if (main_thread.flight_open()) stack.logger().end_flight();
    // Last: the drones are down and the flight log closed before the sidecar's teardown, which
    // may end the process when it cannot finish (the DDS bridge's, under a traffic cut).
    sidecar.reset();
    spdlog::info("skeind: stopped");
  } catch (const std::exception& e) {
    spdlog::error("skeind: {}", e.what());
    ::close(sfd);
    return 1;
  }
  ::close(sfd);
  return 0;
}

}  // namespace skein::daemon
