// Test helpers for the control-socket tests: a fresh /tmp/skein-ctl-* directory and a blocking
// Unix-socket client. Reads are hang-guarded (5 s), never timing assertions.
#pragma once

#include <poll.h>
#include <stdlib.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

namespace skein::test {

struct TempDir {
  std::filesystem::path path;
  TempDir() {
    char tmpl[] = "/tmp/skein-ctl-XXXXXX";
    REQUIRE(::mkdtemp(tmpl) != nullptr);
    path = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
};

// A blocking client. Reads time out after 5 s (a hang guard, not a timing assertion).
struct Client {
  int fd = -1;
  std::string pending;
  explicit Client(const std::string& path) {
    fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    REQUIRE(fd >= 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::strncpy(a.sun_path, path.c_str(), sizeof(a.sun_path) - 1);
    REQUIRE(::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0);
  }
  ~Client() { ::close(fd); }
  void send_raw(const std::string& s) {
    REQUIRE(::send(fd, s.data(), s.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(s.size()));
  }
  // A reply line, or "" at EOF/timeout.
  std::string line() {
    for (;;) {
      if (auto p = pending.find('\n'); p != std::string::npos) {
        std::string l = pending.substr(0, p);
        pending.erase(0, p + 1);
        return l;
      }
      pollfd p{fd, POLLIN, 0};
      if (::poll(&p, 1, 5000) != 1) return "";
      char buf[4096];
      const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
      if (n <= 0) return "";
      pending.append(buf, static_cast<std::size_t>(n));
    }
  }
  nlohmann::json ask(const std::string& req) {
    send_raw(req + "\n");
    const std::string l = line();
    INFO("request " << req << " -> reply '" << l << "'");
    REQUIRE(!l.empty());
    return nlohmann::json::parse(l);
  }
  bool at_eof() {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 5000) != 1) return false;
    char c;
    return ::recv(fd, &c, 1, 0) <= 0;  // EOF, or a reset (the server left our bytes unread)
  }
};

}  // namespace skein::test
