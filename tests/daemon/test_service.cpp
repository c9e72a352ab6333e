// service: sd_notify datagrams read back from a socket the test binds, the watchdog decision,
// the journald log format, and `systemd-analyze verify` of systemd/skeind.service.
#include <poll.h>
#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>
#include <stdlib.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>
#include <catch2/catch.hpp>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <utility>

#include "skein/daemon/service.hpp"

namespace fs = std::filesystem;
using namespace skein::daemon;
using namespace std::chrono_literals;

namespace {

// A Unix datagram socket standing in for systemd's notify socket. `name` starting with '@'
// is abstract; otherwise a path in a fresh temp dir.
struct NotifyListener {
  int fd = -1;
  std::string env;  // the NOTIFY_SOCKET value
  fs::path dir;
  explicit NotifyListener(bool abstract) {
    fd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    REQUIRE(fd >= 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    socklen_t len = 0;
    if (abstract) {
      env = "@skein-test-notify-" + std::to_string(::getpid());
      std::memcpy(a.sun_path, env.data(), env.size());
      a.sun_path[0] = '\0';
      len = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + env.size());
    } else {
      char tmpl[] = "/tmp/skein-notify-XXXXXX";
      REQUIRE(::mkdtemp(tmpl) != nullptr);
      dir = tmpl;
      env = (dir / "notify.sock").string();
      std::memcpy(a.sun_path, env.data(), env.size());
      len = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + env.size() + 1);
    }
    REQUIRE(::bind(fd, reinterpret_cast<sockaddr*>(&a), len) == 0);
    ::setenv("NOTIFY_SOCKET", env.c_str(), 1);
  }
  ~NotifyListener() {
    ::unsetenv("NOTIFY_SOCKET");
    ::close(fd);
    if (!dir.empty()) fs::remove_all(dir);
  }
  // Next datagram, or "" if none arrives within 2 s (a hang guard, not a timing assertion).
  std::string next() {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 2000) != 1) return "";
    char buf[4096];
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    return n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : std::string();
  }
};

}  // namespace

TEST_CASE("service: notify messages reach a path NOTIFY_SOCKET") {
  NotifyListener l(false);
  CHECK(service::ready());
  CHECK(l.next() == "READY=1");
  CHECK(service::status("flying v\ncircle"));
  CHECK(l.next() == "STATUS=flying v circle");
  CHECK(service::watchdog());
  CHECK(l.next() == "WATCHDOG=1");
  CHECK(service::stopping());
  CHECK(l.next() == "STOPPING=1");
  CHECK(service::reloading());
  const std::string r = l.next();
  CHECK(std::regex_match(r, std::regex("RELOADING=1\nMONOTONIC_USEC=[0-9]+")));
  CHECK(service::notify("FDSTORE=0\nERRNO=5"));
  CHECK(l.next() == "FDSTORE=0\nERRNO=5");
}

TEST_CASE("service: notify works with an abstract NOTIFY_SOCKET") {
  NotifyListener l(true);
  CHECK(service::ready());
  CHECK(l.next() == "READY=1");
}

TEST_CASE("service: notify is a no-op without or with a bad NOTIFY_SOCKET") {
  ::unsetenv("NOTIFY_SOCKET");
  CHECK_FALSE(service::ready());
  ::setenv("NOTIFY_SOCKET", "relative/path", 1);
  CHECK_FALSE(service::watchdog());
  ::setenv("NOTIFY_SOCKET", ("/" + std::string(200, 'x')).c_str(), 1);  // too long for sun_path
  CHECK_FALSE(service::watchdog());
  ::setenv("NOTIFY_SOCKET", "/nonexistent/skein/notify.sock", 1);
  CHECK_FALSE(service::ready());
  ::unsetenv("NOTIFY_SOCKET");
  CHECK_FALSE(service::notify(""));
}

TEST_CASE("service: watchdog_interval reads WATCHDOG_USEC and honours WATCHDOG_PID") {
  ::unsetenv("WATCHDOG_USEC");
  ::unsetenv("WATCHDOG_PID");
  CHECK_FALSE(service::watchdog_interval());
  ::setenv("WATCHDOG_USEC", "2000000", 1);
  REQUIRE(service::watchdog_interval());
  CHECK(*service::watchdog_interval() == 2s);
  ::setenv("WATCHDOG_PID", std::to_string(::getpid()).c_str(), 1);
  CHECK(service::watchdog_interval() == std::optional<std::chrono::microseconds>(2s));
  ::setenv("WATCHDOG_PID", std::to_string(::getpid() + 1).c_str(), 1);  // meant for another process
  CHECK_FALSE(service::watchdog_interval());
  ::unsetenv("WATCHDOG_PID");
  for (const char* bad : {"", "0", "-5", "12abc", "abc", "99999999999999999999999"}) {
    ::setenv("WATCHDOG_USEC", bad, 1);
    CHECK_FALSE(service::watchdog_interval());
  }
  ::unsetenv("WATCHDOG_USEC");
}

TEST_CASE("service: Watchdog pings while the heartbeat advances and stops when it stalls") {
  service::Watchdog w(1000ms, 500ms);
  std::uint64_t hb = 100;
  // First observation is only a baseline.
  CHECK_FALSE(w.update(hb, 0ms));
  CHECK_FALSE(w.healthy());
  // Heartbeat advancing every 100 ms: a ping at most once per 1000 ms.
  int pings = 0;
  for (int t = 100; t <= 3000; t += 100) {
    hb += 5;
    if (w.update(hb, std::chrono::milliseconds(t))) ++pings;
    CHECK(w.healthy());
  }
  CHECK(pings == 3);  // at 100, 1100, 2100 ms
  // Stall: the counter stops. Within stall_after still healthy, then never a ping again.
  CHECK(w.update(hb, 3100ms));  // 1000 ms after the last ping at 2100, 100 ms stalled: healthy
  int late_pings = 0;
  for (int t = 3200; t <= 10000; t += 100)
    if (w.update(hb, std::chrono::milliseconds(t))) ++late_pings;
  CHECK(late_pings == 0);
  CHECK_FALSE(w.healthy());
  // The loop recovers: pings resume at once.
  hb += 1;
  CHECK(w.update(hb, 10100ms));
  CHECK(w.healthy());
}

TEST_CASE("service: a heartbeat that never advances never pings") {
  auto w = service::Watchdog::for_interval(2s);
  for (int t = 0; t < 5000; t += 100) CHECK_FALSE(w.update(42, std::chrono::milliseconds(t)));
}

TEST_CASE("service: journald format carries sd-daemon priorities and no timestamp") {
  CHECK(service::sd_priority(spdlog::level::critical) == 2);
  CHECK(service::sd_priority(spdlog::level::err) == 3);
  CHECK(service::sd_priority(spdlog::level::warn) == 4);
  CHECK(service::sd_priority(spdlog::level::info) == 6);
  CHECK(service::sd_priority(spdlog::level::debug) == 7);

  std::ostringstream os;
  auto sink = std::make_shared<spdlog::sinks::ostream_sink_st>(os);
  spdlog::logger lg("skeind", sink);
  lg.set_level(spdlog::level::trace);
  lg.set_formatter(service::make_formatter(true));
  lg.error("mocap lost");
  lg.info("ready");
  lg.debug("tick");
  CHECK(os.str() == "<3>[skeind] mocap lost\n<6>[skeind] ready\n<7>[skeind] tick\n");

  std::ostringstream tty;
  spdlog::logger lg2("skeind", std::make_shared<spdlog::sinks::ostream_sink_st>(tty));
  lg2.set_formatter(service::make_formatter(false));
  lg2.warn("low battery");
  CHECK(std::regex_match(
      tty.str(),
      std::regex(
          R"(\[\d{4}-\d\d-\d\d \d\d:\d\d:\d\d\.\d{3}\] \[warning\] \[skeind\] low battery\n)")));
}

TEST_CASE("service: under_systemd follows JOURNAL_STREAM / INVOCATION_ID") {
  ::unsetenv("JOURNAL_STREAM");
  ::unsetenv("INVOCATION_ID");
  CHECK_FALSE(service::under_systemd());
  ::setenv("INVOCATION_ID", "0123456789abcdef", 1);
  CHECK(service::under_systemd());
  ::unsetenv("INVOCATION_ID");
  ::setenv("JOURNAL_STREAM", "8:12345", 1);
  CHECK(service::under_systemd());
  ::unsetenv("JOURNAL_STREAM");
}

namespace {
bool have_systemd_analyze() {
  return std::system("command -v systemd-analyze >/dev/null 2>&1") == 0;
}

/// A copy of systemd/skeind.service in a fresh temp dir whose ExecStart names an existing binary
/// (verify insists that it exists): the built skeind, or a stand-in when it is not built here.
fs::path unit_copy() {
  const fs::path unit = fs::path(SKEIN_SOURCE_DIR) / "systemd" / "skeind.service";
  std::ifstream in(unit);
  REQUIRE(in);
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  const fs::path built = fs::path(SKEIN_BIN_DIR) / "skeind";
  const std::string exe = fs::exists(built) ? built.string() : std::string("/bin/true");
  const std::string from = "/usr/bin/skeind";
  const auto pos = text.find("ExecStart=" + from);
  REQUIRE(pos != std::string::npos);
  text.replace(pos + 10, from.size(), exe);
  char tmpl[] = "/tmp/skein-unit-XXXXXX";
  REQUIRE(::mkdtemp(tmpl) != nullptr);
  const fs::path copy = fs::path(tmpl) / "skeind.service";
  std::ofstream(copy) << text;
  return copy;
}

/// Runs `cmd` with its output in a file next to `unit`; returns {exit status, output}.
std::pair<int, std::string> run_beside(const fs::path& unit, const std::string& cmd) {
  const fs::path out = unit.parent_path() / "out.txt";
  const int rc = std::system((cmd + " >'" + out.string() + "' 2>&1").c_str());
  std::ifstream o(out);
  std::stringstream os;
  os << o.rdbuf();
  return {rc, os.str()};
}
}  // namespace

TEST_CASE("service: systemd-analyze verify accepts systemd/skeind.service") {
  if (!have_systemd_analyze()) {
    WARN("systemd-analyze not installed: skipped");
    return;
  }
  const fs::path copy = unit_copy();
  const auto [rc, out] =
      run_beside(copy, "systemd-analyze verify --man=no '" + copy.string() + "'");
  INFO("systemd-analyze said:\n" << out);
  CHECK(rc == 0);
  // Warnings about the unit itself (not about the host) must not appear either.
  CHECK(out.find("skeind.service:") == std::string::npos);
  fs::remove_all(copy.parent_path());
}

TEST_CASE("service: systemd-analyze security rates skeind.service 2.0 or lower (OK)") {
  if (!have_systemd_analyze()) {
    WARN("systemd-analyze not installed: skipped");
    return;
  }
  const fs::path copy = unit_copy();
  const auto [rc, out] =
      run_beside(copy, "systemd-analyze security --offline=true '" + copy.string() + "'");
  INFO("systemd-analyze security said:\n" << out);
  REQUIRE(rc == 0);
  const std::string key = "Overall exposure level for skeind.service: ";
  const auto pos = out.find(key);
  REQUIRE(pos != std::string::npos);
  const double score = std::strtod(out.c_str() + pos + key.size(), nullptr);
  std::printf("systemd-analyze security: skeind.service exposure %.1f\n", score);
  CHECK(score > 0.0);  // parsed
  CHECK(score <= 2.0);
  fs::remove_all(copy.parent_path());
}
