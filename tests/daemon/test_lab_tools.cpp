// skeinctl's lab tools: `lab station` against a fake drone (a UDP socket on 127.0.0.x in the
// test, never the default 192.168.10.1), the credential checks, and the scan printers.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>
#include <catch2/catch.hpp>

#include <atomic>
#include <cstring>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "skein/daemon/ctl_client.hpp"
#include "skein/daemon/lab_tools.hpp"
#include "skein/tello/cidr.hpp"

using namespace skein::daemon::ctl;

namespace {

using Script = std::map<std::string, std::string>;
/// A drone on 127.0.3.71 at a port of its own (ephemeral: the test cases of this file run in
/// parallel under ctest -j) answering from a script (datagram -> reply; none: silence).
class FakeDrone {
 public:
  explicit FakeDrone(std::map<std::string, std::string> script) : script_(std::move(script)) {
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = 0;
    a.sin_addr.s_addr = htonl(*skein::tello::parse_ipv4("127.0.3.71"));
    REQUIRE(::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0);
    socklen_t len = sizeof a;
    REQUIRE(::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len) == 0);
    port_ = ntohs(a.sin_port);
    thread_ = std::thread([this] { run(); });
  }
  ~FakeDrone() {
    received();
    ::close(fd_);
  }
  int port() const noexcept { return port_; }
  /// Stops the drone and returns what it received.
  std::vector<std::string> received() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    return got_;
  }

 private:
  void run() {
    while (!stop_) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 10) <= 0) continue;
      char buf[256];
      sockaddr_in from{};
      socklen_t len = sizeof from;
      const ssize_t n =
          ::recvfrom(fd_, buf, sizeof buf, 0, reinterpret_cast<sockaddr*>(&from), &len);
      if (n <= 0) continue;
      const std::string d(buf, static_cast<std::size_t>(n));
      got_.push_back(d);
      const auto it = script_.find(d.rfind("ap ", 0) == 0 ? std::string("ap") : d);
      if (it != script_.end())
        ::sendto(fd_, it->second.data(), it->second.size(), 0, reinterpret_cast<sockaddr*>(&from),
                 len);
    }
  }
  std::map<std::string, std::string> script_;
  int fd_ = -1;
  int port_ = 0;
  std::atomic<bool> stop_{false};
  std::vector<std::string> got_;
  std::thread thread_;
};

StationOptions options(const FakeDrone& d) {
  StationOptions o;
  o.ssid = "LabNet";
  o.password = "secret123";
  o.drone_ip = "127.0.3.71";
  o.drone_port = d.port();
  o.bind_ip = "127.0.0.1";
  o.timeout_s = 0.3;
  return o;
}

}  // namespace

TEST_CASE("lab station: a Tello EDU takes ap and says it reboots") {
  std::ostringstream out, err;
  int rc = -1;
  std::vector<std::string> got;
  {
    FakeDrone d(
        {{"command", "ok"}, {"sn?", "0TQZH79ED00W3D"}, {"ap", "OK,drone will reboot in 3s"}});
    rc = station(options(d), out, err);
    got = d.received();
  }
  CHECK(rc == kAccepted);
  REQUIRE(got.size() == 3);
  CHECK(got[0] == "command");
  CHECK(got[1] == "sn?");
  CHECK(got[2] == "ap LabNet secret123");
  CHECK(out.str().find("0TQZH79ED00W3D") != std::string::npos);
  CHECK(out.str().find("2.4 GHz") != std::string::npos);
  CHECK(out.str().find("5 s") != std::string::npos);
  CHECK(out.str().find("lab scan") != std::string::npos);
  CHECK(err.str().empty());
}

TEST_CASE("lab station: a plain Tello is silent to ap, an error reply, no reply at all") {
  {
    std::ostringstream out, err;
    FakeDrone d(Script{{"command", "ok"}, {"sn?", "PLAIN01"}});
    CHECK(station(options(d), out, err) == kRefused);
    CHECK(err.str().find("plain Tello") != std::string::npos);
  }
  {
    std::ostringstream out, err;
    FakeDrone d(Script{{"command", "ok"}, {"sn?", "EDU01"}, {"ap", "error"}});
    CHECK(station(options(d), out, err) == kRefused);
    CHECK(err.str().find("refused `ap`") != std::string::npos);
  }
  {
    std::ostringstream out, err;
    FakeDrone d(Script{});
    CHECK(station(options(d), out, err) == kNoConnect);
    CHECK(err.str().find("drone's own Wi-Fi") != std::string::npos);
    CHECK(d.received() == std::vector<std::string>{"command"});
  }
}

TEST_CASE("lab station: credentials with spaces or out of bounds are refused before sending") {
  CHECK(station_credentials_error("LabNet", "secret123").empty());
  CHECK(station_credentials_error("Lab Net", "x").find("space") != std::string::npos);
  CHECK(station_credentials_error("LabNet", "se cret").find("--password") != std::string::npos);
  CHECK_FALSE(station_credentials_error("", "x").empty());
  CHECK_FALSE(station_credentials_error(std::string(33, 'a'), "x").empty());
  CHECK_FALSE(station_credentials_error("a", std::string(64, 'b')).empty());
  CHECK_FALSE(station_credentials_error("a\n", "b").empty());
  FakeDrone d(Script{{"command", "ok"}});
  StationOptions o = options(d);
  o.ssid = "my lab";
  std::ostringstream out, err;
  CHECK(station(o, out, err) == kUsage);
  CHECK(d.received().empty());  // nothing was sent
}

TEST_CASE("lab scan: the printers and the JSON round trip") {
  std::vector<skein::tello::SweptDrone> v(2);
  v[0].address = *skein::tello::parse_ipv4("10.0.0.12");
  std::strcpy(v[0].serial, "SN12");
  v[0].battery = 80;
  v[0].sdk = 30;
  v[0].snr = 90;
  v[0].reply_ms = 4.5;
  v[1].address = *skein::tello::parse_ipv4("10.0.0.5");  // no serial, unknowns
  const auto back = scan_from_json(scan_to_json(v));
  REQUIRE(back.size() == 2);
  CHECK(skein::tello::ipv4_text(back[0].address) == "10.0.0.5");  // sorted by address
  CHECK(std::string(back[1].serial) == "SN12");
  CHECK(back[1].reply_ms == Approx(4.5));
  const std::string yaml = scan_yaml(back);
  CHECK(yaml.find("drones:\n  - name: uav1\n    ip: 10.0.0.5\n") != std::string::npos);
  CHECK(yaml.find("  - name: uav2\n    ip: 10.0.0.12\n    serial: \"SN12\"\n    body_name: uav2") !=
        std::string::npos);
  CHECK(yaml.find("# ") == 0);
  const std::string table = scan_table(back);
  CHECK(table.find("SN12") != std::string::npos);
  CHECK(table.find("3.0") != std::string::npos);
  CHECK(table.find("2 drones answered") != std::string::npos);
  std::ostringstream out, err;
  CHECK(lab_scan(ScanOptions{}, "", "", ScanFormat::table, out, err) == kUsage);
  CHECK(err.str().find("--subnet") != std::string::npos);
  ScanOptions bad;
  bad.subnets = {"10.0.0.1/24"};
  CHECK(lab_scan(bad, "", "", ScanFormat::table, out, err) == kUsage);
  CHECK(err.str().find("host bits") != std::string::npos);
}
