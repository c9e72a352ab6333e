// sd_notify without libsystemd, the watchdog decision and the logging setup (see service.hpp).
#include "skein/daemon/service.hpp"

#include "skein/rt/clock.hpp"

#include <spdlog/pattern_formatter.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <time.h>
#include <unistd.h>

#include <charconv>
#include <cstdlib>
#include <cstring>

namespace skein::daemon::service {

namespace {

bool parse_u64(const char* s, std::uint64_t& out) noexcept {
  if (s == nullptr || *s == '\0') return false;
  const char* end = s + std::strlen(s);
  auto [p, ec] = std::from_chars(s, end, out);
  return ec == std::errc() && p == end;
}

// Sends one datagram; the buffer is the caller's. Not control-loop safe (syscalls).
bool send_datagram(const char* data, std::size_t len) noexcept {
  const char* path = std::getenv("NOTIFY_SOCKET");
  if (path == nullptr || path[0] == '\0') return false;
  const std::size_t plen = std::strlen(path);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (plen >= sizeof(addr.sun_path)) return false;
  if (path[0] != '/' && path[0] != '@') return false;
  std::memcpy(addr.sun_path, path, plen);
  if (path[0] == '@') addr.sun_path[0] = '\0';  // abstract namespace
  // An abstract address is exactly as long as its name; a path one includes the NUL.
  const socklen_t alen =
      static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + plen + (path[0] == '@' ? 0 : 1));
  const int fd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return false;
  const ssize_t n = ::sendto(fd, data, len, MSG_NOSIGNAL, reinterpret_cast<sockaddr*>(&addr), alen);
  ::close(fd);
  return n == static_cast<ssize_t>(len);
}

// Builds "<prefix><text>" into a fixed buffer (no allocation), newlines replaced by spaces.
bool send_prefixed(std::string_view prefix, std::string_view text) noexcept {
  char buf[1024];
  std::size_t n = 0;
  for (char c : prefix)
    if (n < sizeof(buf)) buf[n++] = c;
  for (char c : text)
    if (n < sizeof(buf)) buf[n++] = (c == '\n' || c == '\r') ? ' ' : c;
  return send_datagram(buf, n);
}

}  // namespace

bool notify(std::string_view state) noexcept {
  if (state.empty()) return false;
  return send_datagram(state.data(), state.size());
}

bool ready() noexcept {
  return notify("READY=1");
}
bool status(std::string_view text) noexcept {
  return send_prefixed("STATUS=", text);
}
bool watchdog() noexcept {
  return notify("WATCHDOG=1");
}
bool stopping() noexcept {
  return notify("STOPPING=1");
}

bool reloading() noexcept {
  const std::uint64_t usec = static_cast<std::uint64_t>(rt::mono_ns()) / 1000u;
  char buf[64] = "RELOADING=1\nMONOTONIC_USEC=";
  const std::size_t head = std::strlen(buf);
  auto [p, ec] = std::to_chars(buf + head, buf + sizeof(buf), usec);
  if (ec != std::errc()) return notify("RELOADING=1");
  return send_datagram(buf, static_cast<std::size_t>(p - buf));
}

std::optional<std::chrono::microseconds> watchdog_interval() noexcept {
  std::uint64_t usec = 0;
  if (!parse_u64(std::getenv("WATCHDOG_USEC"), usec) || usec == 0) return std::nullopt;
  if (const char* pid_s = std::getenv("WATCHDOG_PID"); pid_s != nullptr) {
    std::uint64_t pid = 0;
    if (!parse_u64(pid_s, pid) || pid != static_cast<std::uint64_t>(::getpid()))
      return std::nullopt;
  }
  if (usec > static_cast<std::uint64_t>(std::chrono::microseconds::max().count()) / 2)
    return std::nullopt;
  return std::chrono::microseconds(static_cast<std::int64_t>(usec));
}

// ---- Watchdog ----------------------------------------------------------------------------

Watchdog::Watchdog(std::chrono::nanoseconds ping_period,
                   std::chrono::nanoseconds stall_after) noexcept
    : period_(ping_period), stall_after_(stall_after) {}

Watchdog Watchdog::for_interval(std::chrono::microseconds interval) noexcept {
  return Watchdog(interval / 2, interval / 4);
}

bool Watchdog::update(std::uint64_t heartbeat, std::chrono::nanoseconds now) noexcept {
  if (!seen_) {
    seen_ = true;
    last_value_ = heartbeat;
    healthy_ = false;
    return false;
  }
  if (heartbeat != last_value_) {
    last_value_ = heartbeat;
    last_advance_ = now;
    advanced_ = true;
  }
  healthy_ = advanced_ && (now - last_advance_) <= stall_after_;
  if (!healthy_) return false;
  if (pinged_ && (now - last_ping_) < period_) return false;
  pinged_ = true;
  last_ping_ = now;
  return true;
}

// ---- logging -----------------------------------------------------------------------------

bool under_systemd() noexcept {
  const char* js = std::getenv("JOURNAL_STREAM");
  const char* inv = std::getenv("INVOCATION_ID");
  return (js != nullptr && js[0] != '\0') || (inv != nullptr && inv[0] != '\0');
}

int sd_priority(spdlog::level::level_enum level) noexcept {
  switch (level) {
    case spdlog::level::critical:
      return 2;
    case spdlog::level::err:
      return 3;
    case spdlog::level::warn:
      return 4;
    case spdlog::level::info:
      return 6;
    default:
      return 7;  // debug, trace
  }
}

namespace {
// "%*" in the pattern: the sd-daemon priority digit of the message's level.
class PriorityFlag final : public spdlog::custom_flag_formatter {
 public:
  void format(const spdlog::details::log_msg& msg, const std::tm&,
              spdlog::memory_buf_t& dest) override {
    const char c = static_cast<char>('0' + sd_priority(msg.level));
    dest.push_back(c);
  }
  std::unique_ptr<custom_flag_formatter> clone() const override {
    return std::make_unique<PriorityFlag>();
  }
};
}  // namespace

std::unique_ptr<spdlog::formatter> make_formatter(bool systemd) {
  auto f = std::make_unique<spdlog::pattern_formatter>();
  if (systemd) {
    f->add_flag<PriorityFlag>('*').set_pattern("<%*>[%n] %v");
  } else {
    f->set_pattern("[%Y-%m-%d %H:%M:%S.%e] [%^%l%$] [%n] %v");
  }
  return f;
}

void setup_logging(spdlog::level::level_enum level, const std::string& name) {
  const bool sd = under_systemd();
  std::shared_ptr<spdlog::logger> logger;
  if (sd) {
    logger =
        std::make_shared<spdlog::logger>(name, std::make_shared<spdlog::sinks::stderr_sink_mt>());
  } else {
    logger = std::make_shared<spdlog::logger>(
        name, std::make_shared<spdlog::sinks::stderr_color_sink_mt>());
  }
  logger->set_formatter(make_formatter(sd));
  logger->set_level(level);
  logger->flush_on(spdlog::level::warn);
  spdlog::set_default_logger(std::move(logger));
}

}  // namespace skein::daemon::service
