// skeinctl's lab tools (see lab_tools.hpp).
#include "skein/daemon/lab_tools.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <sstream>
#include <thread>

#include "skein/config/loader.hpp"
#include "skein/daemon/ctl_client.hpp"
#include "skein/tello/cidr.hpp"
#include "skein/tello/sdk.hpp"

namespace skein::daemon::ctl {
namespace {

using nlohmann::json;

std::int64_t mono_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

/// One UDP socket bound to bind_ip:0 (ephemeral port), closed on scope exit.
class Udp {
 public:
  explicit Udp(const std::string& bind_ip) {
    const auto local = tello::parse_ipv4(bind_ip);
    if (!local) throw Failure{kUsage, "--bind '" + bind_ip + "' is not an IPv4 address"};
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (fd_ < 0) throw Failure{kNoConnect, std::string("socket: ") + std::strerror(errno)};
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(*local);
    a.sin_port = 0;
    if (::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
      const int e = errno;
      ::close(fd_);
      throw Failure{kNoConnect, "cannot bind " + bind_ip + ": " + std::strerror(e)};
    }
  }
  ~Udp() { ::close(fd_); }
  Udp(const Udp&) = delete;
  Udp& operator=(const Udp&) = delete;

  void send(std::uint32_t address, int port, std::string_view d) const {
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(address);
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    (void)::sendto(fd_, d.data(), d.size(), 0, reinterpret_cast<sockaddr*>(&a), sizeof a);
  }
  /// Waits up to timeout_ms for one datagram; false on timeout.
  bool receive(int timeout_ms, std::uint32_t& from, int& from_port, std::string& bytes) const {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, std::max(0, timeout_ms)) <= 0) return false;
    char buf[2048];
    sockaddr_in a{};
    socklen_t len = sizeof a;
    const ssize_t n = ::recvfrom(fd_, buf, sizeof buf, 0, reinterpret_cast<sockaddr*>(&a), &len);
    if (n < 0) return false;
    from = ntohl(a.sin_addr.s_addr);
    from_port = ntohs(a.sin_port);
    bytes.assign(buf, static_cast<std::size_t>(n));
    return true;
  }

 private:
  int fd_ = -1;
};

struct UdpSweepTransport final : tello::SweepTransport {
  const Udp& udp;
  int port;
  UdpSweepTransport(const Udp& u, int p) : udp(u), port(p) {}
  void send_to(std::uint32_t a, std::string_view d) override { udp.send(a, port, d); }
};

std::string fixed(double v, int decimals) {
  char b[32];
  std::snprintf(b, sizeof b, "%.*f", decimals, v);
  return b;
}

std::string or_dash(int v, const std::string& suffix = "") {
  return v < 0 ? "-" : std::to_string(v) + suffix;
}

std::string sdk_text(int sdk) {
  if (sdk < 0) return "-";
  if (sdk == 13) return "1.3";
  return std::to_string(sdk / 10) + "." + std::to_string(sdk % 10);
}

}  // namespace

std::vector<tello::SweptDrone> scan_udp(const ScanOptions& o) {
  if (o.subnets.empty())
    throw Failure{kUsage,
                  "no subnet to scan: give --subnet CIDR (e.g. --subnet 192.168.1.0/24) or a "
                  "--config whose tello.discovery lists some"};
  if (!std::isfinite(o.rate_hz) || o.rate_hz < 1 || o.rate_hz > 10000)
    throw Failure{kUsage, "--rate must be 1..10000 datagrams/s"};
  if (!std::isfinite(o.timeout_s) || o.timeout_s <= 0 || o.timeout_s > 600)
    throw Failure{kUsage, "--timeout must be in (0, 600] s"};
  std::vector<std::uint32_t> hosts;
  for (const std::string& s : o.subnets) {
    std::string why;
    const auto subnet = tello::parse_cidr(s, why);
    if (!subnet) throw Failure{kUsage, "--subnet: " + why};
    const auto h = tello::subnet_hosts(*subnet);
    hosts.insert(hosts.end(), h.begin(), h.end());
  }
  Udp udp(o.bind_ip);
  UdpSweepTransport tx(udp, o.drone_port);
  tello::SweepParams p;
  p.rate_hz = o.rate_hz;
  p.total_timeout_ns = static_cast<std::int64_t>(o.timeout_s * 1e9);
  tello::Sweep sweep(hosts, p);
  std::string bytes;
  while (!sweep.done()) {
    sweep.tick(mono_ns(), tx);
    std::uint32_t from = 0;
    int port = 0;
    // Drain what arrived, then tick again within ~2 ms (the rate limit paces the sends).
    while (udp.receive(2, from, port, bytes))
      if (port == o.drone_port) sweep.on_reply(from, bytes, mono_ns());
  }
  return sweep.found();
}

json scan_to_json(const std::vector<tello::SweptDrone>& drones) {
  json a = json::array();
  for (const auto& d : drones)
    a.push_back({{"ip", tello::ipv4_text(d.address)},
                 {"serial", d.serial},
                 {"battery", d.battery},
                 {"sdk", d.sdk},
                 {"snr", d.snr},
                 {"reply_ms", d.reply_ms}});
  return a;
}

std::vector<tello::SweptDrone> scan_from_json(const json& drones) {
  std::vector<tello::SweptDrone> out;
  if (!drones.is_array()) return out;
  for (const json& j : drones) {
    if (!j.is_object() || !j.contains("ip") || !j["ip"].is_string()) continue;
    const auto a = tello::parse_ipv4(j["ip"].get<std::string>());
    if (!a) continue;
    tello::SweptDrone d;
    d.address = *a;
    const std::string sn = j.value("serial", std::string());
    if (tello::is_serial(sn)) std::memcpy(d.serial, sn.data(), sn.size());
    d.battery = j.value("battery", -1);
    d.sdk = j.value("sdk", -1);
    d.snr = j.value("snr", -1);
    d.reply_ms = j.value("reply_ms", -1.0);
    out.push_back(d);
  }
  std::sort(out.begin(), out.end(),
            [](const auto& x, const auto& y) { return x.address < y.address; });
  return out;
}

std::string scan_table(const std::vector<tello::SweptDrone>& drones) {
  std::ostringstream s;
  char line[160];
  std::snprintf(line, sizeof line, "%-15s  %-20s  %7s  %3s  %4s  %8s\n", "ADDRESS", "SERIAL",
                "BATTERY", "SDK", "SNR", "REPLY");
  s << line;
  for (const auto& d : drones) {
    const std::string reply = d.reply_ms < 0 ? "-" : fixed(d.reply_ms, 1) + " ms";
    std::snprintf(line, sizeof line, "%-15s  %-20s  %7s  %3s  %4s  %8s\n",
                  tello::ipv4_text(d.address).c_str(), d.serial[0] ? d.serial : "(no reply)",
                  or_dash(d.battery, "%").c_str(), sdk_text(d.sdk).c_str(), or_dash(d.snr).c_str(),
                  reply.c_str());
    s << line;
  }
  s << drones.size() << (drones.size() == 1 ? " drone" : " drones") << " answered\n";
  return s.str();
}

std::string scan_yaml(const std::vector<tello::SweptDrone>& drones) {
  std::ostringstream s;
  s << "# From skeinctl lab scan: check each body_name against the rigid body the mocap software\n"
       "# streams for that drone (names here are only uav1.. in address order).\n"
       "drones:\n";
  int n = 0;
  for (const auto& d : drones) {
    const std::string name = "uav" + std::to_string(++n);
    s << "  - name: " << name << "\n    ip: " << tello::ipv4_text(d.address) << "\n";
    if (d.serial[0] != '\0')
      s << "    serial: \"" << d.serial << "\"\n";
    else
      s << "    # no serial: it did not answer sn?\n";
    s << "    body_name: " << name << "\n";
  }
  return s.str();
}

int lab_scan(ScanOptions o, const std::string& socket, const std::string& config_file,
             ScanFormat format, std::ostream& out, std::ostream& err) {
  try {
    if (!config_file.empty()) {
      auto loaded = skein::config::load_config_file(config_file);
      if (!loaded.ok())
        throw Failure{kUsage, "cannot read " + config_file + ":\n" +
                                  skein::config::format_errors(loaded.errors)};
      if (o.subnets.empty()) o.subnets = loaded.config->tello.discovery;
      o.drone_port = loaded.config->tello.drone_port;
    }
    if (o.subnets.empty())
      throw Failure{kUsage,
                    "no subnet to scan: give --subnet CIDR (e.g. --subnet 192.168.1.0/24) or a "
                    "--config whose tello.discovery lists some"};
    for (const std::string& s : o.subnets) {  // a usage error before any connection or datagram
      std::string why;
      if (!tello::parse_cidr(s, why)) throw Failure{kUsage, "--subnet: " + why};
    }
    std::ostream& note = format == ScanFormat::table ? out : err;
    std::vector<tello::SweptDrone> drones;
    bool via_daemon = false;
    if (!socket.empty() || !config_file.empty()) {
      std::unique_ptr<Connection> c;
      try {
        c = std::make_unique<Connection>(socket_path(socket, config_file));
      } catch (const Failure&) {
        // skeind is not running: sweep from our own socket below
      }
      if (c) {
        const json reply = json::parse(
            c->request({{"cmd", "lab_scan"}, {"subnets", o.subnets}, {"timeout_s", o.timeout_s}}),
            nullptr, false);
        if (!reply.is_object() || !reply.value("ok", false))
          throw Failure{kRefused, "skeind refused lab_scan: " +
                                      (reply.is_object() ? reply.value("error", reply.dump())
                                                         : std::string("a bad reply"))};
        drones = scan_from_json(reply.value("drones", json::array()));
        via_daemon = true;
      }
    }
    if (!via_daemon) drones = scan_udp(o);
    note << (via_daemon ? "scanned through skeind (it holds the command port)"
                        : "scanned from an own socket (skeind not running)")
         << "\n";
    if (format == ScanFormat::json)
      out << scan_to_json(drones).dump(2) << "\n";
    else if (format == ScanFormat::yaml)
      out << scan_yaml(drones);
    else
      out << scan_table(drones);
    return kAccepted;
  } catch (const Failure& f) {
    err << "skeinctl: " << f.message << "\n";
    return f.code;
  }
}

std::string station_credentials_error(const std::string& ssid, const std::string& password) {
  auto bad = [](const std::string& what, const std::string& v) -> std::string {
    for (const unsigned char c : v) {
      if (c == ' ' || c == '\t')
        return what +
               " contains a space: the Tello SDK splits `ap <ssid> <password>` on spaces, so it "
               "cannot be sent (rename the network or use another one)";
      if (c < 0x20 || c == 0x7f) return what + " contains a control character";
    }
    return "";
  };
  if (ssid.empty()) return "--ssid is empty";
  if (ssid.size() > 32) return "--ssid is longer than 32 bytes (the Wi-Fi limit)";
  if (password.size() > 63) return "--password is longer than 63 bytes (the WPA limit)";
  if (auto e = bad("--ssid", ssid); !e.empty()) return e;
  return bad("--password", password);
}

int station(const StationOptions& o, std::ostream& out, std::ostream& err) {
  if (const std::string e = station_credentials_error(o.ssid, o.password); !e.empty()) {
    err << "skeinctl: " << e << "\n";
    return kUsage;
  }
  const auto drone = tello::parse_ipv4(o.drone_ip);
  if (!drone) {
    err << "skeinctl: --drone-ip '" << o.drone_ip << "' is not an IPv4 address\n";
    return kUsage;
  }
  if (!std::isfinite(o.timeout_s) || o.timeout_s <= 0 || o.timeout_s > 60) {
    err << "skeinctl: --timeout must be in (0, 60] s\n";
    return kUsage;
  }
  const Udp udp(o.bind_ip);
  const int wait_ms = static_cast<int>(o.timeout_s * 1000);
  const std::string where = o.drone_ip + ":" + std::to_string(o.drone_port);
  // Sends `text` and waits for a reply from the drone's address and port ("" on timeout).
  auto ask = [&](std::string_view text) -> std::string {
    udp.send(*drone, o.drone_port, text);
    const std::int64_t end = mono_ns() + static_cast<std::int64_t>(wait_ms) * 1'000'000;
    std::string bytes;
    for (;;) {
      const std::int64_t left_ms = (end - mono_ns()) / 1'000'000;
      if (left_ms <= 0) return "";
      std::uint32_t from = 0;
      int port = 0;
      if (udp.receive(static_cast<int>(left_ms), from, port, bytes) && from == *drone &&
          port == o.drone_port && tello::parse_reply(bytes).kind != tello::ReplyKind::garbage)
        return bytes;
    }
  };
  // The firmware drops a command closer than ~0.1 s to the previous one (tello-sdk.md).
  auto gap = [] { std::this_thread::sleep_for(std::chrono::milliseconds(150)); };

  const std::string hello = ask("command");
  if (hello.empty()) {
    err << "skeinctl: no reply to `command` from " << where
        << ": are you on the drone's own Wi-Fi (TELLO-XXXXXX), and is it powered on? "
           "(--drone-ip if it is not at 192.168.10.1)\n";
    return kNoConnect;
  }
  if (tello::parse_reply(hello).kind != tello::ReplyKind::ok) {
    err << "skeinctl: the drone at " << where << " refused `command`: '"
        << tello::parse_reply(hello).text << "'\n";
    return kRefused;
  }
  gap();
  const std::string sn_reply = ask("sn?");  // the Reply views into it: keep it alive
  const tello::Reply sn = tello::parse_reply(sn_reply);
  const bool has_sn = sn.kind == tello::ReplyKind::value && tello::is_serial(sn.text);
  out << "drone at " << where << ", serial " << (has_sn ? std::string(sn.text) : "(none)") << "\n";
  gap();
  const std::string ap = "ap " + o.ssid + " " + o.password;
  const std::string answer = ask(ap);
  if (answer.empty()) {
    err << "skeinctl: no reply to `ap`: a plain Tello ignores it (station mode needs a Tello "
           "EDU); an EDU that is rebooting may also miss it: try again\n";
    return kRefused;
  }
  const tello::Reply r = tello::parse_reply(answer);
  if (r.kind == tello::ReplyKind::unknown_command) {
    err << "skeinctl: the drone does not know `ap` (a plain Tello, or EDU firmware too old for "
           "station mode): it cannot join a router\n";
    return kRefused;
  }
  if (r.kind != tello::ReplyKind::ok) {
    err << "skeinctl: the drone refused `ap`: '" << r.text << "'\n";
    return kRefused;
  }
  out << "ok: the drone answered '" << answer.substr(0, answer.find_last_not_of("\r\n") + 1)
      << "'\n"
      << "It reboots and joins the network '" << o.ssid
      << "' (only 2.4 GHz networks work), then gets its address by DHCP:\n"
         "find it with `skeinctl lab scan --subnet <your lab subnet>` (serial "
      << (has_sn ? std::string(sn.text) : "unknown") << ").\n"
      << "To undo station mode, hold the drone's power button for 5 s (it returns to its own "
         "access point).\n";
  return kAccepted;
}

}  // namespace skein::daemon::ctl
