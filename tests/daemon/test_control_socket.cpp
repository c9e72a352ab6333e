// Control socket: request parsing, the access rule, and the socket itself with the test
// playing the control loop on a thread. Sockets: Unix sockets in fresh /tmp/skein-ctl-* dirs.
#include <grp.h>
#include <poll.h>
#include <stdlib.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>
#include <catch2/catch.hpp>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "skein/config/config.hpp"
#include "skein/daemon/control_socket.hpp"
#include "skein/daemon/preflight_report.hpp"
#include "skein/daemon/status.hpp"
#include "socket_client.hpp"

namespace fs = std::filesystem;
using namespace skein::daemon;
using nlohmann::json;
using namespace std::chrono_literals;

namespace {

ParsedRequest ok(std::string_view line) {
  auto r = parse_request(line);
  INFO(line);
  if (auto* e = std::get_if<std::string>(&r)) FAIL("unexpected error: " << *e);
  return std::get<ParsedRequest>(r);
}

std::string err(std::string_view line) {
  auto r = parse_request(line);
  INFO(line);
  REQUIRE(std::holds_alternative<std::string>(r));
  return std::get<std::string>(r);
}

using skein::test::Client;
using skein::test::TempDir;

// The test's stand-in for the control loop: accepts every request except a formation named
// "nope"; a reload is accepted and the config it replaces (here: the new one, for simplicity)
// handed back for the socket side to free.
struct FakeLoop {
  skein::rt::SpscRing<OpRequest>& in;
  skein::rt::SpscRing<OpReply>& out;
  std::atomic<bool> stop{false};
  std::atomic<int> seen{0};
  std::atomic<int> reloads{0};
  std::string last_arg, last_arg2;  // read after join
  OpKind last_kind = OpKind::stop;
  std::thread th;
  FakeLoop(skein::rt::SpscRing<OpRequest>& i, skein::rt::SpscRing<OpReply>& o) : in(i), out(o) {
    th = std::thread([this] {
      while (!stop.load()) {
        OpRequest r;
        if (!in.pop(r)) {
          std::this_thread::sleep_for(1ms);
          continue;
        }
        OpReply rep;
        rep.id = r.id;
        last_kind = r.kind;
        last_arg = r.arg;
        last_arg2 = r.arg2;
        rep.accepted = !(r.kind == OpKind::formation && std::string(r.arg) == "nope");
        if (!rep.accepted) set_field(rep.reason, "no formation 'nope'");
        if (r.kind == OpKind::reload) {
          if (r.new_config != nullptr && r.new_config->leader == "uav1") reloads.fetch_add(1);
          rep.release = r.new_config;
          set_field(rep.reason, "reloaded");
        }
        while (!out.push(rep)) std::this_thread::sleep_for(1ms);
        seen.fetch_add(1);
      }
    });
  }
  ~FakeLoop() { join(); }
  void join() {
    stop = true;
    if (th.joinable()) th.join();
  }
};

struct Fixture {
  TempDir tmp;
  std::string path = (tmp.path / "run" / "skeind.sock").string();  // "run/" is missing: created
  skein::rt::SpscRing<OpRequest> to_loop{8};
  skein::rt::SpscRing<OpReply> from_loop{8};
  std::atomic<bool> reload_valid{true};
  ControlSocketOptions opts() const {
    ControlSocketOptions o;
    o.path = path;
    return o;
  }
  StatusProvider status = [] {
    Status s;
    s.state = "flying";
    s.formation = "v";
    s.trajectory = "circle";
    s.loop.rate_hz = 50;
    s.loop.lateness_p99_us = 120;
    s.counters["mocap_short"] = 3;
    DroneStatus d;
    d.name = "uav1";
    d.role = "leader";
    d.link = "ok";
    d.flight = "flying";
    d.battery = 87;
    d.mocap_age_ms = 8;
    d.position = {1, 2, 1};
    s.drones.push_back(d);
    return to_json(s);
  };
  Reloader reloader = [this] {
    ReloadOutcome r;
    if (reload_valid) {
      r.config = std::make_unique<skein::config::Config>();
      r.config->leader = "uav1";
    } else {
      r.errors = "skein.yaml:3: drones[0].ip: '10.0.0.x' is not an IPv4 address";
    }
    return r;
  };
};

}  // namespace

TEST_CASE("control socket: parse_request accepts each command with its fields") {
  CHECK(ok(R"({"cmd":"status"})").kind == ParsedRequest::Kind::status);
  CHECK(ok(R"({"cmd":"reload"})").kind == ParsedRequest::Kind::reload);
  auto s = ok(R"({"cmd":"start","formation":"v","trajectory":"circle"})");
  CHECK(s.kind == ParsedRequest::Kind::op);
  CHECK(s.op.kind == OpKind::start);
  CHECK(std::string(s.op.arg) == "v");
  CHECK(std::string(s.op.arg2) == "circle");
  auto s2 = ok(R"({"cmd":"start"})");
  CHECK(std::string(s2.op.arg).empty());
  CHECK(std::string(s2.op.arg2).empty());
  CHECK(ok(R"({"cmd":"stop"})").op.kind == OpKind::stop);
  CHECK(ok(R"({"cmd":"hold"})").op.kind == OpKind::hold);
  auto f = ok(R"({"cmd":"formation","name":"line"})");
  CHECK(f.op.kind == OpKind::formation);
  CHECK(std::string(f.op.arg) == "line");
  auto t = ok(R"( {"name":"figure8","cmd":"trajectory"} )");
  CHECK(t.op.kind == OpKind::trajectory);
  CHECK(std::string(t.op.arg) == "figure8");
  CHECK(std::string(ok(R"({"cmd":"land"})").op.arg).empty());
  auto l = ok(R"({"cmd":"land","drone":"uav2"})");
  CHECK(l.op.kind == OpKind::land);
  CHECK(std::string(l.op.arg) == "uav2");
  CHECK(ok(R"({"cmd":"emergency","confirm":true})").op.kind == OpKind::emergency);
}

TEST_CASE("control socket: parse_request names what is wrong") {
  CHECK(err("{\"cmd\":").rfind("malformed JSON: ", 0) == 0);
  CHECK(err("not json").rfind("malformed JSON: ", 0) == 0);
  CHECK(err("[1,2]") == "request must be a JSON object, got array");
  CHECK(err("{}") == "missing field 'cmd'");
  CHECK(err(R"({"cmd":5})") == "field 'cmd' must be a string, got number");
  CHECK(
      err(R"({"cmd":"fly"})").rfind("unknown cmd \"fly\" (known: status, preflight, reload,", 0) ==
      0);
  CHECK(err(R"({"cmd":"stop","now":true})") == "unexpected field \"now\" for cmd 'stop'");
  CHECK(err(R"({"cmd":"start","formation":3})") ==
        "field 'formation' must be a string, got number");
  CHECK(err(R"({"cmd":"formation"})") == "missing field 'name' for cmd 'formation'");
  CHECK(err(R"({"cmd":"formation","name":""})") == "field 'name' must not be empty");
  CHECK(err(R"({"cmd":"trajectory","name":null})") == "field 'name' must be a string, got null");
  CHECK(err(R"({"cmd":"emergency"})") == "missing field 'confirm' for cmd 'emergency'");
  CHECK(err(R"({"cmd":"emergency","confirm":"yes"})") ==
        "field 'confirm' must be a boolean, got string");
  CHECK(err(R"({"cmd":"emergency","confirm":false})") == "emergency needs \"confirm\": true");
  CHECK(err(R"({"cmd":"land","drone":")" + std::string(48, 'a') + "\"}") ==
        "field 'drone' is too long (48 bytes, max 47)");
  CHECK(err(R"({"cmd":"land","drone":"a\u0000b"})") == "field 'drone' contains a NUL character");
  // Invalid UTF-8 is a parse error, never a crash.
  CHECK(err("{\"cmd\":\"\xff\"}").rfind("malformed JSON: ", 0) == 0);
}

TEST_CASE("control socket: one name table per enum: commands, op names and counters") {
  // The whole known-command list, in its order (the unknown-cmd message names it).
  CHECK(err(R"({"cmd":"fly"})") ==
        "unknown cmd \"fly\" (known: status, preflight, reload, start, stop, formation, "
        "trajectory, hold, land, emergency, identify)");
  for (const auto& [kind, name] : kOpKindNames) {
    CHECK(skein::core::parse(kOpKindNames, name) == kind);
    CHECK(skein::core::name_of(kOpKindNames, kind) == name);
  }
  ControlCounters c;
  for (std::size_t i = 0; i < kControlCounterCount; ++i) c.value[i] = 100 + i;
  CHECK(c[ControlCounter::requests] == 100);
  CHECK(c[ControlCounter::loop_timeouts] == 109);
  const auto list = counter_list(c);
  const std::vector<std::pair<std::string, std::uint64_t>> want = {
      {"control_malformed_json", 101},    {"control_unknown_cmd", 102},
      {"control_bad_request", 103},       {"control_line_too_long", 104},
      {"control_too_many_clients", 105},  {"control_evicted_idle", 106},
      {"control_permission_denied", 107}, {"control_busy", 108},
      {"control_loop_timeouts", 109}};
  CHECK(list == want);
}

TEST_CASE("control socket: peer_allowed admits root, the daemon's uid and group members") {
  const gid_t sup[] = {27, 1001};
  CHECK(peer_allowed(0, 0, {}, 500, std::nullopt));
  CHECK(peer_allowed(500, 500, {}, 500, std::nullopt));
  CHECK_FALSE(peer_allowed(1000, 1000, {}, 500, std::nullopt));
  CHECK_FALSE(peer_allowed(1000, 1000, sup, 500, std::nullopt));  // no group configured
  CHECK(peer_allowed(1000, 1001, {}, 500, gid_t{1001}));          // primary gid
  CHECK(peer_allowed(1000, 1000, sup, 500, gid_t{1001}));         // supplementary
  CHECK_FALSE(peer_allowed(1000, 1000, sup, 500, gid_t{2000}));
  // groups_of root contains its primary group.
  const auto g = groups_of(0, 0);
  CHECK(std::find(g.begin(), g.end(), gid_t{0}) != g.end());
  CHECK(groups_of(static_cast<uid_t>(4000000000u), 1).empty());  // unknown uid
}

TEST_CASE("control socket: flight commands travel to the loop and its replies come back") {
  Fixture fx;
  FakeLoop loop(fx.to_loop, fx.from_loop);
  ControlSocket cs(fx.opts(), fx.to_loop, fx.from_loop, fx.status, fx.reloader);
  cs.start();
  struct stat st {};
  REQUIRE(::stat(fx.path.c_str(), &st) == 0);
  CHECK(S_ISSOCK(st.st_mode));
  CHECK((st.st_mode & 0777) == 0660);

  Client c(fx.path);
  json r = c.ask(R"({"cmd":"start","formation":"v","trajectory":"circle"})");
  CHECK(r["ok"] == true);
  CHECK(r["message"] == "start accepted");
  r = c.ask(R"({"cmd":"formation","name":"nope"})");
  CHECK(r["ok"] == false);
  CHECK(r["error"] == "no formation 'nope'");
  // Errors leave the connection usable.
  r = c.ask("{oops");
  CHECK(r["ok"] == false);
  CHECK(r["error"].get<std::string>().rfind("malformed JSON", 0) == 0);
  r = c.ask(R"({"cmd":"land","drone":"uav2"})");
  CHECK(r["ok"] == true);
  // Two requests in one write get two replies, in order.
  c.send_raw("{\"cmd\":\"hold\"}\r\n{\"cmd\":\"bogus\"}\n");
  json a = json::parse(c.line());
  json b = json::parse(c.line());
  CHECK(a["ok"] == true);
  CHECK(a["message"] == "hold accepted");
  CHECK(b["ok"] == false);
  r = c.ask("   ");
  CHECK(r["error"] == "empty request");

  r = c.ask(R"({"cmd":"status"})");
  REQUIRE(r["ok"] == true);
  CHECK(r["status"]["state"] == "flying");
  CHECK(r["status"]["drones"][0]["name"] == "uav1");
  CHECK(r["status"]["loop"]["rate_hz"] == 50.0);
  CHECK(loop.seen == 4);  // status, errors and empty lines never reach the loop
  cs.stop();
  loop.join();
  CHECK(loop.last_kind == OpKind::hold);
  CHECK_FALSE(fs::exists(fx.path));
}

TEST_CASE("control socket: preflight is answered here, a failing one refuses start") {
  Fixture fx;
  FakeLoop loop(fx.to_loop, fx.from_loop);
  // The provider's verdict, switched by the test; `on_ground` false: the fleet is flying.
  std::atomic<bool> battery_ok{false}, on_ground{true};
  std::atomic<int> for_start_calls{0};
  PreflightProvider preflight = [&](bool for_start) -> json {
    if (for_start) {
      for_start_calls.fetch_add(1);
      if (!on_ground) return nullptr;
    }
    skein::core::PreflightCheck c;
    c.name = "battery";
    c.drone = "uav2";
    c.pass = battery_ok;
    c.measured = battery_ok ? "87 % >= 20 %" : "12 % < 20 %";
    c.advice = battery_ok ? "" : "charge or swap the battery";
    return preflight_json(std::vector<skein::core::PreflightCheck>{c});
  };
  ControlSocket cs(fx.opts(), fx.to_loop, fx.from_loop, fx.status, fx.reloader, preflight);
  cs.start();
  Client c(fx.path);
  json r = c.ask(R"({"cmd":"preflight"})");
  REQUIRE(r["ok"] == true);
  CHECK(r["preflight"]["pass"] == false);
  CHECK(r["preflight"]["checks"][0]["name"] == "battery");
  CHECK(r["preflight"]["checks"][0]["drone"] == "uav2");
  CHECK(for_start_calls == 0);
  CHECK(err(R"({"cmd":"preflight","now":1})") == "unexpected field \"now\" for cmd 'preflight'");

  r = c.ask(R"({"cmd":"start"})");
  CHECK(r["ok"] == false);
  CHECK(r["error"] == "preflight failed: battery uav2: 12 % < 20 % (charge or swap the battery)");
  CHECK(r["preflight"]["pass"] == false);
  CHECK(for_start_calls == 1);
  CHECK(loop.seen == 0);  // refused here: the loop never saw it

  battery_ok = true;
  r = c.ask(R"({"cmd":"start"})");
  CHECK(r["ok"] == true);
  CHECK(r["message"] == "start accepted");
  on_ground = false;  // flying: no preflight, the loop decides
  battery_ok = false;
  r = c.ask(R"({"cmd":"start"})");
  CHECK(r["ok"] == true);
  CHECK(loop.seen == 2);
  // Other commands never run preflight.
  r = c.ask(R"({"cmd":"hold"})");
  CHECK(r["ok"] == true);
  CHECK(for_start_calls == 3);
  cs.stop();
}

TEST_CASE("control socket: without a preflight provider, preflight is refused, start goes on") {
  Fixture fx;
  FakeLoop loop(fx.to_loop, fx.from_loop);
  ControlSocket cs(fx.opts(), fx.to_loop, fx.from_loop, fx.status, fx.reloader);
  cs.start();
  Client c(fx.path);
  json r = c.ask(R"({"cmd":"preflight"})");
  CHECK(r["ok"] == false);
  CHECK(r["error"] == "preflight is not available");
  r = c.ask(R"({"cmd":"start"})");
  CHECK(r["ok"] == true);
  cs.stop();
}

TEST_CASE("control socket: reload validates outside the loop and frees the released config") {
  Fixture fx;
  FakeLoop loop(fx.to_loop, fx.from_loop);
  ControlSocket cs(fx.opts(), fx.to_loop, fx.from_loop, fx.status, fx.reloader);
  cs.start();
  Client c(fx.path);
  fx.reload_valid = false;
  json r = c.ask(R"({"cmd":"reload"})");
  CHECK(r["ok"] == false);
  CHECK(r["error"] ==
        "reload refused, running config kept: skein.yaml:3: drones[0].ip: '10.0.0.x' is not an "
        "IPv4 address");
  CHECK(loop.seen == 0);
  fx.reload_valid = true;
  r = c.ask(R"({"cmd":"reload"})");
  CHECK(r["ok"] == true);
  CHECK(r["message"] == "reloaded");
  CHECK(loop.reloads == 1);  // the loop got the new config (ASan checks that it is freed once)
}

TEST_CASE("control socket: a silent loop times out, a full queue answers busy") {
  Fixture fx;
  auto o = fx.opts();
  o.reply_timeout = 200ms;
  ControlSocket cs(o, fx.to_loop, fx.from_loop, fx.status, fx.reloader);
  cs.start();
  {
    Client c(fx.path);
    json r = c.ask(R"({"cmd":"stop"})");  // nobody pops: no reply
    CHECK(r["ok"] == false);
    CHECK(r["error"] == "control loop did not answer within 200 ms");
  }
  // The ring (8 slots) now holds 1; fill it with 7 more from separate connections.
  std::vector<std::unique_ptr<Client>> clients;
  for (int i = 0; i < 7; ++i) {
    clients.push_back(std::make_unique<Client>(fx.path));
    clients.back()->send_raw("{\"cmd\":\"hold\"}\n");
    // Wait (hang-guarded) until the socket thread pushed it.
    for (int k = 0; k < 5000 && fx.to_loop.size() < static_cast<std::size_t>(i + 2); ++k)
      std::this_thread::sleep_for(1ms);
  }
  REQUIRE(fx.to_loop.size() == 8);
  Client c(fx.path);
  json r = c.ask(R"({"cmd":"hold"})");
  CHECK(r["ok"] == false);
  CHECK(r["error"] == "busy: the control loop's request queue is full");
  // A reload refused as busy frees its config itself (ASan would report a leak otherwise).
  r = c.ask(R"({"cmd":"reload"})");
  CHECK(r["error"] == "busy: the control loop's request queue is full");
  // Status does not need the loop.
  CHECK(c.ask(R"({"cmd":"status"})")["ok"] == true);
  for (auto& cl : clients) CHECK(json::parse(cl->line())["ok"] == false);  // timed out
  // The loop comes back: late replies to timed-out requests are dropped, their configs freed.
  OpRequest req;
  while (fx.to_loop.pop(req)) {
    OpReply rep;
    rep.id = req.id;
    rep.accepted = true;
    rep.release = new skein::config::Config();
    fx.from_loop.push(rep);
  }
  CHECK(c.ask(R"({"cmd":"status"})")["ok"] == true);
}

TEST_CASE("control socket: over-long lines are refused and the connection closed") {
  Fixture fx;
  auto o = fx.opts();
  o.max_line = 256;
  ControlSocket cs(o, fx.to_loop, fx.from_loop, fx.status, fx.reloader);
  cs.start();
  Client c(fx.path);
  c.send_raw(std::string(1000, 'x'));
  json r = json::parse(c.line());
  CHECK(r["error"] == "request line too long (max 256 bytes)");
  CHECK(c.at_eof());
}

TEST_CASE("control socket: stale socket files are replaced, live ones and other files refused") {
  Fixture fx;
  fs::create_directories(fs::path(fx.path).parent_path());
  {  // a stale socket: bound, then its owner went away without unlinking
    const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::strncpy(a.sun_path, fx.path.c_str(), sizeof(a.sun_path) - 1);
    REQUIRE(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0);
    ::close(fd);
  }
  REQUIRE(fs::exists(fx.path));
  ControlSocket cs(fx.opts(), fx.to_loop, fx.from_loop, fx.status, fx.reloader);
  REQUIRE_NOTHROW(cs.start());
  CHECK(Client(fx.path).ask(R"({"cmd":"status"})")["ok"] == true);

  ControlSocket second(fx.opts(), fx.to_loop, fx.from_loop, fx.status, fx.reloader);
  CHECK_THROWS_WITH(second.start(), Catch::Contains("another process is listening"));
  cs.stop();

  const std::string file = (fx.tmp.path / "file").string();
  std::ofstream(file) << "x";
  auto o = fx.opts();
  o.path = file;
  ControlSocket third(o, fx.to_loop, fx.from_loop, fx.status, fx.reloader);
  CHECK_THROWS_WITH(third.start(), Catch::Contains("exists and is not a socket"));
  CHECK(fs::exists(file));

  o.path = fx.path;
  o.group = "no-such-group-skein";
  ControlSocket fourth(o, fx.to_loop, fx.from_loop, fx.status, fx.reloader);
  CHECK_THROWS_WITH(fourth.start(), Catch::Contains("'no-such-group-skein' is not a known group"));
}

namespace {
// Forks a child that drops to uid/gid 65534 (nobody/nogroup), asks for status, and returns
// the reply line it got (via a pipe). Needs root.
std::string ask_as_nobody(const std::string& path) {
  int p[2];
  REQUIRE(::pipe(p) == 0);
  const pid_t pid = ::fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    ::close(p[0]);
    if (::setgroups(0, nullptr) != 0 || ::setgid(65534) != 0 || ::setuid(65534) != 0) ::_exit(2);
    const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::strncpy(a.sun_path, path.c_str(), sizeof(a.sun_path) - 1);
    if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) ::_exit(3);
    // The daemon may refuse and close before our request is written: no SIGPIPE, and read
    // whatever reply is there even if the write failed.
    const char req[] = "{\"cmd\":\"status\"}\n";
    (void)::send(fd, req, sizeof req - 1, MSG_NOSIGNAL);
    char buf[512];
    ssize_t n;
    while ((n = ::read(fd, buf, sizeof buf)) > 0) {  // up to the end of the reply line
      if (::write(p[1], buf, static_cast<std::size_t>(n)) < 0) ::_exit(5);
      if (std::memchr(buf, '\n', static_cast<std::size_t>(n)) != nullptr) break;
    }
    ::_exit(0);
  }
  ::close(p[1]);
  std::string got;
  char buf[512];
  ssize_t n;
  while ((n = ::read(p[0], buf, sizeof buf)) > 0) got.append(buf, static_cast<std::size_t>(n));
  ::close(p[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  INFO("child status " << status << ", got '" << got << "'");
  REQUIRE(WIFEXITED(status));
  REQUIRE(WEXITSTATUS(status) == 0);
  return got;
}
}  // namespace

TEST_CASE("control socket: other users are refused unless in the configured group") {
  if (::geteuid() != 0) {
    WARN("not root: cannot act as another user; skipped");
    return;
  }
  Fixture fx;
  fs::create_directories(fs::path(fx.path).parent_path());
  fs::permissions(fx.tmp.path, fs::perms::all);  // let nobody reach the socket
  fs::permissions(fs::path(fx.path).parent_path(), fs::perms::all);
  {
    ControlSocket cs(fx.opts(), fx.to_loop, fx.from_loop, fx.status, fx.reloader);
    cs.start();
    ::chmod(fx.path.c_str(), 0666);  // let nobody connect, so the credential check decides
    const json r = json::parse(ask_as_nobody(fx.path));
    CHECK(r["ok"] == false);
    CHECK(r["error"] == "permission denied: uid 65534 is not root or the daemon's user (uid 0)");
  }
  if (!getgrnam("nogroup")) {
    WARN("no group 'nogroup': group case skipped");
    return;
  }
  auto o = fx.opts();
  o.group = "nogroup";
  ControlSocket cs(o, fx.to_loop, fx.from_loop, fx.status, fx.reloader);
  cs.start();
  struct stat st {};
  REQUIRE(::stat(fx.path.c_str(), &st) == 0);
  CHECK(st.st_gid == getgrnam("nogroup")->gr_gid);     // chgrp'd
  const json r = json::parse(ask_as_nobody(fx.path));  // gid 65534 = nogroup: allowed
  CHECK(r["ok"] == true);
  CHECK(r["status"]["state"] == "flying");
}

TEST_CASE("status: to_json follows the schema and the table shows it") {
  Status s;
  s.state = "holding";
  s.formation = "line";
  s.trajectory = "hover";
  s.loop = {49.9, 180, 2};
  s.counters["short_packet"] = 4;
  DroneStatus d;
  d.name = "uav2";
  d.link = "ok";
  d.flight = "flying";
  d.battery = 55;
  d.mocap_age_ms = 12;
  d.position = {0.5, -1.25, 1.0};
  d.yaw = 0.5;
  d.formation_error_m = 0.042;
  s.drones.push_back(d);
  const json j = to_json(s);
  CHECK(j["state"] == "holding");
  CHECK(j["loop"]["overruns"] == 2);
  CHECK(j["counters"]["short_packet"] == 4);
  CHECK(j["drones"][0]["position"] == json::array({0.5, -1.25, 1.0}));
  CHECK(j["drones"][0]["role"] == "follower");
  const std::string t = format_status_table(j);
  CHECK(t.find("state: holding   formation: line   trajectory: hover") != std::string::npos);
  CHECK(t.find("49.9 Hz") != std::string::npos);
  CHECK(t.find("short_packet=4") != std::string::npos);
  CHECK(t.find("uav2") != std::string::npos);
  CHECK(t.find("0.50 -1.25 1.00") != std::string::npos);
  CHECK(t.find("55%") != std::string::npos);
  CHECK(t.find("0.042") != std::string::npos);
  // VRPN's ping figures on the mocap line; a missing pong is said; drops stay drops only.
  json v = j;
  v["mocap"] = {
      {"protocol", "vrpn 07.35"},
      {"connected", true},
      {"frames", 120},
      {"ping",
       {{"pings", 9}, {"pongs", 8}, {"rtt_ms", 0.4}, {"rtt_max_ms", 1.5}, {"pong_overdue", true}}}};
  const std::string tv = format_status_table(v);
  CHECK(tv.find("mocap: vrpn 07.35   connected true   frames 120   ping rtt 0.4 ms (max 1.5)") !=
        std::string::npos);
  CHECK(tv.find("NO PONG for >= 3 s") != std::string::npos);
  CHECK(tv.find("drops: short_packet=4\n") != std::string::npos);
  v["mocap"]["ping"]["pong_overdue"] = false;
  CHECK(format_status_table(v).find("NO PONG") == std::string::npos);
  v["mocap"]["ping"] = {{"rtt_ms", "x"}, {"pong_overdue", 3}};  // malformed: placeholders
  CHECK_NOTHROW(format_status_table(v));
  // Malformed input prints placeholders, never throws.
  CHECK_NOTHROW(format_status_table(json::parse(R"({"drones":[{"position":"x"},3],"loop":7})")));
  CHECK(format_status_table(json::array()).find("(no drones)") != std::string::npos);
}
