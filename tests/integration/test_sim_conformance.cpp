// skein-sim conformance: the real binary, spoken to over loopback sockets as a client would.
// Fixed ports (127.0.0.11..13:8889, 127.0.0.1:8890, 127.0.0.2:1510, 127.0.0.1:9900), hence here.
// Every wait is bounded; nothing asserts on timing.
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "skein/mocap/natnet.hpp"
#include "udp.hpp"

namespace {

namespace nn = skein::mocap::natnet;
using skein::itest::Udp;
using Clock = std::chrono::steady_clock;

/// The skein-sim process: started with args, waited for its ready line, SIGTERM'd at the end.
struct Sim {
  pid_t pid = -1;
  std::string ready;
  explicit Sim(std::vector<std::string> extra,
               std::string config = std::string(SKEIN_SOURCE_DIR) + "/config/sim.yaml") {
    // The SDK's documented behaviour, answered at once and cleanly (sim.firmware ideal): these
    // tests send commands back to back and compare exact replies. What real firmware adds (reply
    // latency, dropped rapid commands, garbage, no emergency reply) is pinned from the wire by
    // test_firmware.cpp on the realistic firmware.
    std::vector<std::string> args = {std::string(SKEIN_BIN_DIR) + "/skein-sim", "--config", config,
                                     "--firmware", "ideal"};
    args.insert(args.end(), extra.begin(), extra.end());
    int fds[2];
    REQUIRE(pipe(fds) == 0);
    pid = fork();
    REQUIRE(pid >= 0);
    if (pid == 0) {
      dup2(fds[1], 1);
      close(fds[0]);
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(argv[0], argv.data());
      _exit(127);
    }
    close(fds[1]);
    const auto deadline = Clock::now() + std::chrono::seconds(15);
    std::string out;
    while (Clock::now() < deadline && out.find('\n') == std::string::npos) {
      pollfd p{fds[0], POLLIN, 0};
      if (::poll(&p, 1, 200) > 0) {
        char buf[256];
        const ssize_t n = read(fds[0], buf, sizeof buf);
        if (n <= 0) break;
        out.append(buf, static_cast<std::size_t>(n));
      }
    }
    close(fds[0]);
    ready = out.substr(0, out.find('\n'));
    REQUIRE(ready.rfind("skein-sim ready:", 0) == 0);
  }
  ~Sim() {
    if (pid > 0) {
      kill(pid, SIGTERM);
      int st = 0;
      for (int k = 0; k < 50 && waitpid(pid, &st, WNOHANG) == 0; ++k)
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
      if (waitpid(pid, &st, WNOHANG) == 0) {
        kill(pid, SIGKILL);
        waitpid(pid, &st, 0);
      }
    }
  }
};

/// A client like the daemon: one command socket, replies matched by drone address.
struct Client {
  Udp cmd{"127.0.0.1", 0};
  std::optional<std::string> ask(const std::string& c, const char* drone = "127.0.0.11",
                                 double timeout_s = 2.0) {
    cmd.drain();
    cmd.send(c, drone, 8889);
    return cmd.recv(timeout_s);
  }
};

std::string control(const std::string& line) {
  Udp u("127.0.0.1", 0);
  u.send(line, "127.0.0.1", 9900);
  return u.recv(2.0).value_or("<no reply>");
}

struct PoseReply {
  double x = 0, y = 0, z = 0, yaw = 0;
  std::string motor;
};
PoseReply pose(const std::string& drone) {
  std::istringstream in(control("pose " + drone));
  std::string ok;
  PoseReply p;
  in >> ok >> p.x >> p.y >> p.z >> p.yaw >> p.motor;
  REQUIRE(ok == "ok");
  return p;
}

std::map<std::string, std::string> fields(const std::string& state) {
  std::map<std::string, std::string> out;
  std::stringstream ss(state);
  std::string kv;
  while (std::getline(ss, kv, ';')) {
    const auto c = kv.find(':');
    if (c != std::string::npos) out[kv.substr(0, c)] = kv.substr(c + 1);
  }
  return out;
}

void take_off(Client& c, const char* drone = "127.0.0.11") {
  REQUIRE(c.ask("command", drone) == std::optional<std::string>("ok"));
  REQUIRE(c.ask("takeoff", drone, 20.0) == std::optional<std::string>("ok"));
}

/// Streams an rc command at 20 Hz for `seconds` (no replies expected).
void stream_rc(Client& c, const std::string& rc, double seconds, const char* drone = "127.0.0.11") {
  const auto end = Clock::now() + std::chrono::duration<double>(seconds);
  while (Clock::now() < end) {
    c.cmd.send(rc, drone, 8889);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
}

/// A NatNet client of the sim's server (127.0.0.2:1510): CONNECT, MODELDEF, frames.
struct NatNetClient {
  Udp nat{"127.0.0.1", 0};
  nn::ServerInfo si;
  NatNetClient() {
    // CONNECT: id 0 with the full sender record (a strict server, as the sim is, does not answer
    // a CONNECT without one).
    nat.send_bytes(nn::encode_connect({"NatNetLib", {3, 0, 0, 0}, {3, 0, 0, 0}}), "127.0.0.2",
                   1510);
    std::optional<std::string> info;
    for (int k = 0; k < 20; ++k) {
      info = nat.recv(1.0);
      if (info && info->size() >= 2 && static_cast<std::uint8_t>((*info)[0]) == nn::kServerInfo)
        break;
    }
    REQUIRE(info);
    REQUIRE(info->size() == 4 + 279);
    const std::vector<std::uint8_t> ib(info->begin(), info->end());
    REQUIRE_FALSE(nn::decode_server_info(ib, si));
  }
  nn::ModelDef model_def() {
    nat.send_bytes({static_cast<std::uint8_t>(nn::kRequestModelDef), 0, 0, 0}, "127.0.0.2", 1510);
    nn::ModelDef md;
    for (int k = 0; k < 200; ++k) {
      auto p = nat.recv(1.0);
      if (!p || static_cast<std::uint8_t>((*p)[0]) != nn::kModelDef) continue;
      const std::vector<std::uint8_t> b(p->begin(), p->end());
      REQUIRE_FALSE(nn::decode_model_def(b, si.version(), md));
      return md;
    }
    FAIL("no MODELDEF");
    return md;
  }
  void next_frame(nn::Frame& f) {
    for (int k = 0; k < 200; ++k) {
      auto p = nat.recv(1.0);
      if (!p || static_cast<std::uint8_t>((*p)[0]) != nn::kFrameOfData) continue;
      const std::vector<std::uint8_t> b(p->begin(), p->end());
      REQUIRE_FALSE(nn::decode_frame(b, si.version(), f));
      return;
    }
    FAIL("no frame");
  }
  /// The first frame sent after now (older queued frames dropped).
  void fresh_frame(nn::Frame& f) {
    nat.drain();
    next_frame(f);
    next_frame(f);
  }
};

/// The body with streaming id `id` in a frame, or nullptr.
const nn::RigidBody* body_of(const nn::Frame& f, int id) {
  for (std::size_t i = 0; i < f.n_bodies; ++i)
    if (f.bodies[i].id == id) return &f.bodies[i];
  return nullptr;
}

/// config/sim.yaml with `edit` applied (from -> to) and `sim_lines` added to its `sim:` section
/// (the file's last section), written next to the binaries.
std::string lab_file(const std::string& name, const std::string& from, const std::string& to,
                     const std::string& sim_lines) {
  std::ifstream in(std::string(SKEIN_SOURCE_DIR) + "/config/sim.yaml");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  const auto at = text.find(from);
  REQUIRE(at != std::string::npos);
  text.replace(at, from.size(), to);
  const std::string path = std::string(SKEIN_BIN_DIR) + "/" + name;
  std::ofstream(path) << text << "\n" << sim_lines;
  return path;
}

/// Sends `c` to `ip` every 0.5 s until a reply comes (at most `limit_s`); returns it.
std::optional<std::string> ask_until(Client& c, const std::string& cmd, const char* ip,
                                     double limit_s) {
  const auto end = Clock::now() + std::chrono::duration<double>(limit_s);
  while (Clock::now() < end)
    if (auto r = c.ask(cmd, ip, 0.5)) return r;
  return std::nullopt;
}

}  // namespace

TEST_CASE("skein-sim: command, state stream fields, reads, bad and unknown commands") {
  Sim sim({});
  CHECK(sim.ready.find("3 drones") != std::string::npos);
  Udp state("127.0.0.1", 8890);
  Client c;
  CHECK_FALSE(c.ask("battery?", "127.0.0.11", 0.5).has_value());  // not in SDK mode yet
  REQUIRE(c.ask("command") == std::optional<std::string>("ok"));
  std::string from;
  auto s = state.recv(3.0, &from);
  REQUIRE(s);
  CHECK(from == "127.0.0.11");  // sent from the drone's own address
  CHECK(s->substr(s->size() - 2) == "\r\n");
  auto f = fields(s->substr(0, s->size() - 2));
  for (const char* k :
       {"mid",   "x",     "y",   "z", "mpry", "pitch", "roll", "yaw", "vgx", "vgy", "vgz",
        "templ", "temph", "tof", "h", "bat",  "baro",  "time", "agx", "agy", "agz"})
    CHECK(f.count(k) == 1);
  CHECK(f["h"] == "0");
  CHECK(std::stod(f["agz"]) == Approx(-1000).margin(5));
  CHECK(std::stoi(f["bat"]) == 100);

  CHECK(c.ask("battery?") == std::optional<std::string>("100"));
  CHECK(c.ask("sdk?") == std::optional<std::string>("30"));
  CHECK(c.ask("forward 10") == std::optional<std::string>("out of range"));
  CHECK(c.ask("forward 50") == std::optional<std::string>("error Motor stop"));
  CHECK(c.ask("speed fast") == std::optional<std::string>("error"));
  CHECK(c.ask("bogus 1") == std::optional<std::string>("unknown command: bogus 1"));
  CHECK_FALSE(c.ask("rc 0 0 0 0", "127.0.0.11", 0.5).has_value());  // rc: never a reply
  CHECK(c.ask("sn?", "127.0.0.12", 0.5) == std::nullopt);           // uav2 not in SDK mode
  CHECK(c.ask("command", "127.0.0.12") == std::optional<std::string>("ok"));
  CHECK(c.ask("sn?", "127.0.0.12").value_or("").rfind("0TQZK", 0) == 0);
  CHECK(control("gust nobody 1 0 0 1").rfind("error unknown drone", 0) == 0);
  CHECK(control("loss uav1 video 1").rfind("error", 0) == 0);
}

TEST_CASE("skein-sim: rc moves the drone the right way, ground truth records it") {
  const std::string gt = std::string(SKEIN_BIN_DIR) + "/test_sim_ground_truth.csv";
  {
    Sim sim({"--ground-truth", gt});
    Client c;
    take_off(c);
    const PoseReply p0 = pose("uav1");
    CHECK(p0.motor == "flying");
    CHECK(p0.z == Approx(0.8).margin(0.05));
    stream_rc(c, "rc 0 60 0 0", 1.5);  // forward; yaw 0 -> +x
    stream_rc(c, "rc 0 0 0 0", 1.0);
    const PoseReply p1 = pose("uav1");
    CHECK(p1.x - p0.x > 0.3);
    CHECK(std::abs(p1.y - p0.y) < 0.05);
    REQUIRE(c.ask("cw 90", "127.0.0.11", 10.0) == std::optional<std::string>("ok"));
    stream_rc(c, "rc 0 60 0 0", 1.5);  // facing -y after a clockwise quarter turn
    stream_rc(c, "rc 0 0 0 0", 1.0);
    const PoseReply p2 = pose("uav1");
    CHECK(p2.y - p1.y < -0.3);
    CHECK(std::abs(p2.x - p1.x) < 0.05);
    stream_rc(c, "rc 0 0 50 0", 1.0);  // up
    CHECK(pose("uav1").z - p2.z > 0.2);
    CHECK(c.ask("land", "127.0.0.11", 20.0) == std::optional<std::string>("ok"));
  }
  std::ifstream in(gt);
  std::string header, line;
  std::getline(in, header);
  CHECK(header == "time,drone,x,y,z,yaw,vx,vy,vz,motor");
  int rows = 0, flying = 0;
  double max_x = -1e9;
  while (std::getline(in, line)) {
    ++rows;
    if (line.find(",uav1,") != std::string::npos) {
      if (line.find(",flying") != std::string::npos) ++flying;
      max_x = std::max(max_x, std::stod(line.substr(line.find(",uav1,") + 6)));
    }
  }
  CHECK(rows > 600);
  CHECK(flying > 100);
  CHECK(max_x > 0.3);
  std::remove(gt.c_str());
}

TEST_CASE("skein-sim: auto-land fires after --auto-land-s of silence") {
  Sim sim({"--auto-land-s", "3"});
  Client c;
  take_off(c);
  CHECK(pose("uav1").motor == "flying");
  std::string motor;
  for (int k = 0; k < 100 && motor != "landed"; ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    motor = pose("uav1").motor;
  }
  CHECK(motor == "landed");
}

TEST_CASE("skein-sim: the battery drains in flight") {
  Sim sim({"--battery-drain", "3", "--auto-land-s", "5"});
  Client c;
  REQUIRE(c.ask("command") == std::optional<std::string>("ok"));
  const int before = std::stoi(c.ask("battery?").value_or("-1"));
  take_off(c);
  stream_rc(c, "rc 0 0 0 0", 3.0);
  const int after = std::stoi(c.ask("battery?").value_or("-1"));
  CHECK(before == 100);
  CHECK(after < before - 5);  // about 3 %/s for takeoff + 3 s
  CHECK(control("battery uav1 5") == "ok");
  std::string motor;
  for (int k = 0; k < 100 && motor != "landed"; ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    motor = pose("uav1").motor;
  }
  CHECK(motor == "landed");
  CHECK(c.ask("takeoff") == std::optional<std::string>("error Motor stop"));
}

TEST_CASE("skein-sim: NatNet server info, model definitions, frames and occlusion") {
  Sim sim({"--mocap", "natnet"});
  NatNetClient nat;
  CHECK(nat.si.version().major == 3);
  CHECK(nat.si.version().minor == 0);
  const nn::ModelDef md = nat.model_def();
  REQUIRE(md.rigid_bodies.size() == 3);
  CHECK(md.rigid_bodies[0].name == "uav1");
  CHECK(md.rigid_bodies[2].name == "uav3");
  CHECK(md.rigid_bodies[1].id == 2);

  auto f = std::make_unique<nn::Frame>();
  nat.next_frame(*f);
  REQUIRE(f->n_bodies == 3);
  for (std::size_t i = 0; i < 3; ++i) {
    const PoseReply p = pose("uav" + std::to_string(f->bodies[i].id));
    CHECK(f->bodies[i].x == Approx(p.x).margin(0.01));  // mm-level noise
    CHECK(f->bodies[i].y == Approx(p.y).margin(0.01));
    CHECK(f->bodies[i].z == Approx(p.z).margin(0.01));
    CHECK(f->bodies[i].tracking_valid());
  }
  REQUIRE(control("occlude uav2 2.0") == "ok");
  nat.fresh_frame(*f);
  bool uav2_valid = true, uav1_valid = false;
  for (std::size_t i = 0; i < f->n_bodies; ++i) {
    if (f->bodies[i].id == 2) uav2_valid = f->bodies[i].tracking_valid();
    if (f->bodies[i].id == 1) uav1_valid = f->bodies[i].tracking_valid();
  }
  CHECK_FALSE(uav2_valid);
  CHECK(uav1_valid);
}

TEST_CASE("skein-sim: access-point mode, `ap` into station mode, a dhcp fault moves a drone") {
  // uav2 starts on its own access point at 127.0.0.60 with a configured serial; uav3 is a plain
  // Tello. Takes about 12 s (two reboots of 3 s silence, the 3 s before the `ap` reboot).
  const std::string cfg = lab_file("test_sim_ap.yaml", "{name: uav2, ip: 127.0.0.12,",
                                   "{name: uav2, ip: 127.0.0.12, serial: 0TQZKAPTEST2,",
                                   "  access_point: {uav2: 127.0.0.60}\n  plain_tello: [uav3]\n");
  Sim sim({}, cfg);
  Udp state("127.0.0.1", 8890);
  Client c;
  CHECK_FALSE(c.ask("command", "127.0.0.12", 0.5).has_value());  // not at its station address
  REQUIRE(c.ask("command", "127.0.0.60") == std::optional<std::string>("ok"));
  std::string from;
  std::optional<std::string> s;
  for (int k = 0; k < 20 && from != "127.0.0.60"; ++k) s = state.recv(1.0, &from);
  CHECK(from == "127.0.0.60");  // its state, from its access-point address
  CHECK(c.ask("sn?", "127.0.0.60") == std::optional<std::string>("0TQZKAPTEST2"));
  CHECK(c.ask("sdk?", "127.0.0.60") == std::optional<std::string>("30"));
  CHECK(c.ask("ap lab", "127.0.0.60") == std::optional<std::string>("error"));
  CHECK(c.ask("ap lab-wifi secret", "127.0.0.60") ==
        std::optional<std::string>("OK,drone will reboot in 3s"));
  // The reboot: silent, then in station mode at its configured ip, out of SDK mode.
  CHECK(ask_until(c, "command", "127.0.0.12", 12.0) == std::optional<std::string>("ok"));
  CHECK_FALSE(c.ask("command", "127.0.0.60", 0.5).has_value());  // the access point is gone
  CHECK(c.ask("sn?", "127.0.0.12") == std::optional<std::string>("0TQZKAPTEST2"));
  CHECK(pose("uav2").motor == "landed");  // mocap tracks the body as always

  // dhcp: only a loopback address no other drone holds; the move waits for the next reboot.
  CHECK(
      control("dhcp uav2 192.168.10.1").rfind("error dhcp: '192.168.10.1' is not a loopback", 0) ==
      0);
  CHECK(control("dhcp uav2 127.0.0.11") == "error 127.0.0.11 is drone uav1's address");
  REQUIRE(control("dhcp uav2 127.0.0.61") == "ok");
  CHECK(c.ask("sn?", "127.0.0.12") == std::optional<std::string>("0TQZKAPTEST2"));  // not yet
  REQUIRE(control("reboot uav2 1") == "ok");
  CHECK(ask_until(c, "command", "127.0.0.61", 6.0) == std::optional<std::string>("ok"));
  CHECK(c.ask("sn?", "127.0.0.61") == std::optional<std::string>("0TQZKAPTEST2"));
  CHECK_FALSE(c.ask("command", "127.0.0.12", 0.5).has_value());  // the old address is silent

  // The plain Tello: SDK 1.3, no `sdk?`, `ap` ignored; its state has no mission-pad fields.
  REQUIRE(c.ask("command", "127.0.0.13") == std::optional<std::string>("ok"));
  CHECK(c.ask("sdk?", "127.0.0.13") == std::optional<std::string>("unknown command: sdk?"));
  CHECK_FALSE(c.ask("ap lab-wifi secret", "127.0.0.13", 0.5).has_value());
  from.clear();
  state.drain();  // uav1's and uav2's streams queued meanwhile
  for (int k = 0; k < 100 && from != "127.0.0.13"; ++k) s = state.recv(1.0, &from);
  REQUIRE(from == "127.0.0.13");
  CHECK(s->rfind("pitch:", 0) == 0);
  CHECK(s->find("mid:") == std::string::npos);
  CHECK(c.ask("battery?", "127.0.0.13") == std::optional<std::string>("100"));  // no reboot
  std::remove(cfg.c_str());
}

TEST_CASE("skein-sim: mocap faults place, swap, hide/show and up_axis in the NatNet stream") {
  // About 6 s (one takeoff for the airborne `place` refusal).
  Sim sim({"--mocap", "natnet"});
  NatNetClient nat;
  auto f = std::make_unique<nn::Frame>();
  REQUIRE(control("place uav1 2 1 0.5 90") == "ok");
  REQUIRE(control("place uav2 -3 -1 0") == "ok");
  const PoseReply p1 = pose("uav1");
  CHECK(p1.x == Approx(2.0));
  CHECK(p1.y == Approx(1.0));
  CHECK(p1.z == Approx(0.5));
  CHECK(p1.yaw == Approx(std::acos(0.0)).margin(1e-4));
  CHECK(p1.motor == "landed");
  nat.fresh_frame(*f);
  REQUIRE(body_of(*f, 1));
  CHECK(body_of(*f, 1)->x == Approx(2.0).margin(0.01));
  CHECK(body_of(*f, 1)->z == Approx(0.5).margin(0.01));
  CHECK(body_of(*f, 2)->x == Approx(-3.0).margin(0.01));

  // swap: uav1's body (id 1) streams uav2's pose and back; again: normal.
  REQUIRE(control("swap uav1 uav2") == "ok");
  nat.fresh_frame(*f);
  CHECK(body_of(*f, 1)->x == Approx(-3.0).margin(0.01));
  CHECK(body_of(*f, 2)->x == Approx(2.0).margin(0.01));
  CHECK(body_of(*f, 2)->z == Approx(0.5).margin(0.01));
  CHECK(pose("uav1").x == Approx(2.0));  // the truth did not move
  REQUIRE(control("swap uav2 uav1") == "ok");
  nat.fresh_frame(*f);
  CHECK(body_of(*f, 1)->x == Approx(2.0).margin(0.01));

  // hide: not in the frame at all (occlude keeps it, not valid); show: back.
  REQUIRE(control("hide uav3") == "ok");
  nat.fresh_frame(*f);
  CHECK(f->n_bodies == 2);
  CHECK(body_of(*f, 3) == nullptr);
  REQUIRE(control("show uav3") == "ok");
  nat.fresh_frame(*f);
  CHECK(f->n_bodies == 3);
  REQUIRE(body_of(*f, 3));
  CHECK(body_of(*f, 3)->tracking_valid());

  // up_axis y: the height is on the stream's y axis; z: back.
  REQUIRE(control("up_axis y") == "ok");
  nat.fresh_frame(*f);
  const nn::RigidBody* b = body_of(*f, 1);
  CHECK(b->y == Approx(0.5).margin(0.01));
  CHECK(std::hypot(b->x, b->z) == Approx(std::hypot(2.0, 1.0)).margin(0.01));
  REQUIRE(control("up_axis z") == "ok");
  nat.fresh_frame(*f);
  CHECK(body_of(*f, 1)->z == Approx(0.5).margin(0.01));

  // place refuses an airborne drone and bad lines.
  Client c;
  take_off(c, "127.0.0.13");
  CHECK(control("place uav3 0 0 0") == "error place: uav3 is flying, not landed");
  CHECK(control("place uav3 0 0").rfind("error place: expected", 0) == 0);
  CHECK(control("swap uav1 nobody") == "error unknown drone 'nobody'");
  CHECK(control("up_axis x") == "error up_axis: 'x' is not y or z");
}
