// Several daemons, one formation (issue 15): one skein-sim serving uav1..uav4, daemon A (uav1
// the leader, uav2) and daemon B (uav3, uav4: followers of A's leader over DDS, dds.remote_leader)
// side by side on loopback: A commands from 127.0.0.1 (config/sim.yaml's), B from 127.0.0.3 (its
// own tello.local_ip and mocap.local_ip: the sim answers each drone's state to the address that
// sent it `command`, and serves NatNet to each unicast client). The same four-drone mission is
// flown by one daemon first, and each follower's formation error (ground truth, leader frame)
// must be within 0.02 m of it; then A is killed (SIGKILL): B's drones hold, then land. The DDS
// traffic cut (the whole lab in a network namespace of the test's own, DDS ports dropped by
// iptables: B holds, then lands, A flies on) and a late join (B started while A flies: B's drones
// take off, climb and form up on A's leader) are their own cases.
// DDS domain 43, loopback only (the CYCLONEDDS_URI of test_dds_flight.cpp).
#include <sched.h>
#include <catch2/catch.hpp>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <set>
#include <string>
#include <thread>

#include "../lab.hpp"
#include "skein/dds/bridge.hpp"  // kTeardownTimeout_s
#include "skein/dds/loopback.hpp"

using namespace std::chrono_literals;
using skein::itest::GtRow;
using skein::itest::kBin;
using skein::itest::Lab;
using skein::itest::Process;
using skein::itest::wait_until;

namespace {

const char* const kLoopbackUri = skein::dds::kLoopbackCycloneUri;
constexpr int kDomain = 43;

// The demo's V for three followers, written out (a generated V would give daemon A's one
// follower and daemon B's two the same first slots): every follower's slot in leader frame.
const std::map<std::string, std::pair<double, double>> kSlots = {
    {"uav2", {-0.9, 0.9}}, {"uav3", {-0.9, -0.9}}, {"uav4", {-1.8, 1.8}}};

void replace_once(std::string& y, const std::string& from, const std::string& to) {
  const auto p = y.find(from);
  REQUIRE(p != std::string::npos);
  y.replace(p, from.size(), to);
}

// `formations:` .. `default_formation:` line replaced by one formation "v4" with `slots`.
void set_formation(std::string& y, const std::vector<std::string>& followers) {
  const auto a = y.find("\nformations:\n");
  const auto b = y.find("\ndefault_formation:", a);
  REQUIRE((a != std::string::npos && b != std::string::npos));
  const auto e = y.find('\n', b + 1);
  std::string f = "\nformations:\n  v4:\n    slots:\n";
  for (const auto& n : followers) {
    const auto& s = kSlots.at(n);
    f += "      " + n + ": [" + std::to_string(s.first) + ", " + std::to_string(s.second) + "]\n";
  }
  f += "default_formation: v4";
  y.replace(a, e - a, f);
}

void remove_line(std::string& y, const std::string& start) {
  const auto p = y.find(start);
  REQUIRE(p != std::string::npos);
  y.erase(p, y.find('\n', p) + 1 - p);
}

std::string dds_section(const std::string& id, const std::string& remote,
                        const std::string& followers = "") {
  return "\ndds:\n  enabled: true\n  namespace: /skein\n  domain: " + std::to_string(kDomain) +
         "\n  interface: lo\n  peers: [127.0.0.1]\n  daemon_id: " + id + "\n" +
         (remote.empty() ? "" : "  remote_leader: " + remote + "\n") +
         (followers.empty() ? "" : "  follower_daemons: [" + followers + "]\n");
}

// The column the cross-daemon switch goes to (leader frame): its slots cross the V's.
const std::vector<std::pair<double, double>> kColumn = {{-0.9, 0.0}, {-1.8, 0.0}, {-2.7, 0.0}};

// A's formations for the switch across daemons: the V of all three followers (uav3 and uav4
// are daemon b's: allowed with dds.follower_daemons) and the column.
void cross_formations(std::string& y) {
  set_formation(y, {"uav2", "uav3", "uav4"});
  const auto p = y.find("\ndefault_formation:");
  REQUIRE(p != std::string::npos);
  std::string col = "\n  col:\n    slots:\n";
  const char* names[] = {"uav2", "uav3", "uav4"};
  for (std::size_t k = 0; k < 3; ++k)
    col += "      " + std::string(names[k]) + ": [" + std::to_string(kColumn[k].first) + ", " +
           std::to_string(kColumn[k].second) + "]\n";
  y.insert(p, col.substr(0, col.size() - 1));
}

// The sim's lab: four drones, the V of three followers.
void four_drones(std::string& y) {
  replace_once(y, "  - {name: uav3, ip: 127.0.0.13, body_id: 3, body_name: uav3}\n",
               "  - {name: uav3, ip: 127.0.0.13, body_id: 3, body_name: uav3}\n"
               "  - {name: uav4, ip: 127.0.0.14, body_id: 4, body_name: uav4}\n");
  set_formation(y, {"uav2", "uav3", "uav4"});
}

nlohmann::json status_of(const std::string& sock) {
  auto [rc, out] =
      skein::itest::run(kBin + "/skeinctl --socket '" + sock + "' --json status 2>/dev/null");
  const auto j = nlohmann::json::parse(out, nullptr, false);
  if (rc != 0 || !j.is_object()) return nlohmann::json::object();
  return j.contains("status") ? j["status"] : j;
}
std::string state_of(const std::string& sock) {
  const auto s = status_of(sock);
  return s.contains("state") && s["state"].is_string() ? s["state"].get<std::string>() : "";
}
bool linked(const std::string& sock, std::size_t drones) {
  const auto s = status_of(sock);
  if (!s.contains("drones") || s["drones"].size() != drones) return false;
  for (const auto& d : s["drones"])
    if (d.value("link", "") != "ok" || d.value("mocap_age_ms", -1.0) < 0 ||
        d.value("mocap_age_ms", -1.0) > 200)
      return false;
  return true;
}

// Each follower's RMS distance from its slot (ground truth, the leader's true pose, leader
// frame, x/y) over the ground-truth rows [from, to) of each drone.
std::map<std::string, double> formation_rms(const std::string& gt, std::size_t from,
                                            std::size_t to) {
  const auto rows = skein::itest::read_gt(gt);
  const auto& L = rows.at("uav1");
  std::map<std::string, double> out;
  for (const auto& [name, slot] : kSlots) {
    const auto& F = rows.at(name);
    double sum = 0;
    std::size_t n = 0;
    for (std::size_t k = from; k < to && k < F.size() && k < L.size(); ++k) {
      const double dx = F[k].x - L[k].x, dy = F[k].y - L[k].y;
      const double lx = std::cos(L[k].yaw) * dx + std::sin(L[k].yaw) * dy;
      const double ly = -std::sin(L[k].yaw) * dx + std::cos(L[k].yaw) * dy;
      sum += (lx - slot.first) * (lx - slot.first) + (ly - slot.second) * (ly - slot.second);
      ++n;
    }
    out[name] = n > 0 ? std::sqrt(sum / static_cast<double>(n)) : 1e9;
  }
  return out;
}
std::size_t gt_rows(const std::string& gt) {
  const auto rows = skein::itest::read_gt(gt);
  std::size_t n = static_cast<std::size_t>(-1);
  for (const auto& [name, r] : rows) n = std::min(n, r.size());
  return rows.empty() ? 0 : n;
}

// The mission's measured part: once flying, 6 s for the form-up paths to end and the circle's
// ramp-in (control.transition_s 3 s, ramp_s 2 s), then 6 s measured (most of a lap's half).
std::map<std::string, double> measure(const std::string& gt) {
  std::this_thread::sleep_for(6s);
  const std::size_t from = gt_rows(gt);
  std::this_thread::sleep_for(6s);
  return formation_rms(gt, from, gt_rows(gt));
}

// The "formup" events of the newest flight under a daemon's log dir (events.csv), one a line.
std::string formup_events(const std::filesystem::path& log_dir) {
  std::string newest, got;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(log_dir, ec))
    if (e.is_directory() && e.path().string() > newest) newest = e.path().string();
  if (newest.empty()) return got;
  std::ifstream in(newest + "/events.csv");
  for (std::string line; std::getline(in, line);)
    if (line.find("formup") != std::string::npos) got += line + "\n";
  return got;
}

// The form-up's starting geometry from ground truth (the failure output of the switch flight):
// every 0.5 s from the first row where any drone is airborne (z > 0.3 m) for 14 s, the leader's
// world x, y and each follower's position in the leader frame (x, y, dz), with the least
// distance of A's uav2 to B's drones. What the joint plan starts from is in there.
std::string start_geometry(const std::string& gt) {
  const auto rows = skein::itest::read_gt(gt);
  if (!rows.contains("uav1")) return "no ground truth of uav1\n";
  const auto& L = rows.at("uav1");
  std::size_t n = L.size();
  for (const auto& [name, r] : rows) n = std::min(n, r.size());
  std::size_t k0 = n;
  for (std::size_t k = 0; k < n && k0 == n; ++k)
    for (const auto& [name, r] : rows)
      if (r[k].z > 0.3) k0 = k;
  std::string s;
  double next = -1;
  char line[256];
  for (std::size_t k = k0; k < n && L[k].t - (k0 < n ? L[k0].t : 0) <= 14.0; ++k) {
    if (L[k].t < next) continue;
    next = L[k].t + 0.5;
    std::snprintf(line, sizeof line, "t %.1f leader (%.2f, %.2f, %.2f):", L[k].t - L[k0].t, L[k].x,
                  L[k].y, L[k].z);
    s += line;
    double d2 = 1e9;
    for (const char* f : {"uav2", "uav3", "uav4"}) {
      if (!rows.contains(f)) continue;
      const auto& F = rows.at(f)[k];
      const double dx = F.x - L[k].x, dy = F.y - L[k].y;
      const double lx = std::cos(L[k].yaw) * dx + std::sin(L[k].yaw) * dy;
      const double ly = -std::sin(L[k].yaw) * dx + std::cos(L[k].yaw) * dy;
      std::snprintf(line, sizeof line, " %s (%.2f, %.2f, %.2f)", f, lx, ly, F.z - L[k].z);
      s += line;
      if (std::string(f) != "uav2" && rows.contains("uav2")) {
        const auto& U = rows.at("uav2")[k];
        d2 = std::min(d2, std::sqrt((U.x - F.x) * (U.x - F.x) + (U.y - F.y) * (U.y - F.y) +
                                    (U.z - F.z) * (U.z - F.z)));
      }
    }
    std::snprintf(line, sizeof line, " | uav2 to B's %.2f m\n", d2);
    s += line;
  }
  return s;
}

std::string figures(const std::map<std::string, double>& m) {
  std::string s;
  for (const auto& [n, e] : m) s += n + " " + std::to_string(e) + " m  ";
  return s;
}

// Two daemons on one sim: A (uav1, uav2) from the lab's own config, B (uav3, uav4) from
// 127.0.0.3; both linked and seeing their bodies (`with_b` false: B is started later, start_b).
struct TwoDaemons {
  static void daemon_a(std::string& y) {
    remove_line(y, "  - {name: uav3,");
    remove_line(y, "  - {name: uav4,");
    set_formation(y, {"uav2"});
    y += dds_section("a", "");
  }
  // A for switches across daemons: its formations name b's drones, b listed as follower daemon.
  static void daemon_a_cross(std::string& y) {
    remove_line(y, "  - {name: uav3,");
    remove_line(y, "  - {name: uav4,");
    cross_formations(y);
    y += dds_section("a", "", "b");
  }
  explicit TwoDaemons(bool with_b = true, bool cross = false)
      : lab("natnet", env(), false, true, four_drones, cross ? daemon_a_cross : daemon_a, false) {
    const bool a_up = wait_until([&] { return linked(lab.sock(), 2); }, 30s, 250ms);
    INFO("A's log:\n" << lab.daemon->err());
    REQUIRE(a_up);
    if (with_b) start_b();
  }
  void start_b() {
    std::string yb = skein::itest::slurp(lab.cfg_path);
    remove_line(yb, "  - {name: uav1,");
    remove_line(yb, "  - {name: uav2,");
    remove_line(yb, "leader: uav1");
    set_formation(yb, {"uav3", "uav4"});
    replace_once(yb, "  local_ip: 127.0.0.1          # local address the client binds",
                 "  local_ip: 127.0.0.3          # local address the client binds");
    replace_once(yb, "  local_ip: 127.0.0.1         # local address for the command",
                 "  local_ip: 127.0.0.3         # local address for the command");
    yb += dds_section("b", "uav1");
    const std::string b_cfg = lab.dir / "b.yaml";
    std::ofstream(b_cfg) << yb;
    b_sock = lab.dir / "b.sock";
    b = std::make_unique<Process>(
        std::vector<std::string>{kBin + "/skeind", "--config", b_cfg, "--socket", b_sock,
                                 "--log-dir", lab.dir / "flights-b"},
        lab.dir / "b.out", lab.dir / "b.err", env());
    const bool b_up = wait_until([&] { return linked(b_sock, 2); }, 30s, 250ms);
    INFO("B's log:\n" << b->err());
    REQUIRE(b_up);
  }
  static std::vector<std::pair<std::string, std::string>> env() {
    return {{"CYCLONEDDS_URI", kLoopbackUri}};
  }
  // A starts the mission; B (when started) follows into flying.
  void fly(const char* trajectory = "circle") {
    REQUIRE(lab.ctl(std::string("start --formation v4 --trajectory ") + trajectory) == 0);
    REQUIRE(lab.wait_state("flying", 60s));
    if (!b) return;
    CHECK(wait_until([&] { return state_of(b_sock) == "flying"; }, 30s, 250ms));
    CHECK(status_of(b_sock).value("formation", "") == "v4");
  }
  // A's share has stopped: B holds (each drone for the lost leader), then lands (ground truth).
  void b_holds_then_lands(bool then_stop = true) {
    INFO("B's log:\n" << b->err());
    CHECK(wait_until([&] { return state_of(b_sock) == "holding"; }, 5s, 50ms));
    const auto status = status_of(b_sock);  // held: a loop over a temporary's member dangles
    for (const auto& d : status["drones"]) {
      CHECK(d.value("mode", "") == "hold");
      CHECK(d.value("reason", "") == "leader_lost");
    }
    CHECK(wait_until(
        [&] {
          const std::string s = state_of(b_sock);
          return s == "landing" || s == "landed" || s == "idle";
        },
        10s, 100ms));
    CHECK(wait_until(
        [&] {
          const auto rows = skein::itest::read_gt(lab.gt());
          for (const char* n : {"uav3", "uav4"})
            if (rows.at(n).empty() || rows.at(n).back().motor != "landed" ||
                rows.at(n).back().z > 0.05)
              return false;
          return true;
        },
        20s, 500ms));
    if (then_stop) stop_b();
  }
  void stop_b() {
    b->signal(SIGTERM);
    CHECK(b->wait_exit(60s) == 0);
  }

  Lab lab;
  std::string b_sock;
  std::unique_ptr<Process> b;
};

// The lab in a network namespace of this test process's own (unshare(CLONE_NEWNET): every
// child it starts is in it; its lo brought up): the cut's iptables rule lives and dies with it,
// and nothing else on the machine sees the lab or the rule. "" when made, else why it cannot be
// (no root, no unshare, no ip): the cut case is then skipped. Call before any child starts.
std::string private_netns() {
  if (geteuid() != 0) return "needs root (a network namespace and iptables)";
  if (skein::itest::run("command -v ip >/dev/null && command -v iptables >/dev/null").first != 0)
    return "needs the ip (iproute2) and iptables commands (tools/setup installs them)";
  if (unshare(CLONE_NEWNET) != 0)
    return std::string("unshare(CLONE_NEWNET): ") + std::strerror(errno);
  if (skein::itest::run("ip link set lo up 2>&1").first != 0)
    return "ip link set lo up failed in the new network namespace";
  // iptables itself must work here (the nf_tables or ip_tables kernel support): a no-op listing.
  if (skein::itest::run("iptables -S INPUT >/dev/null 2>&1").first != 0)
    return "iptables does not work in the network namespace (no kernel packet filter?)";
  return "";
}

// Cyclone's UDP ports for domain d (the RTPS port formula, PB 7400, DG 250, PG 2; d0 0, d1 10,
// d2 1, d3 11: every discovery and user port, multicast and unicast, of any participant index
// under 120 lies in [PB + DG d, PB + DG d + 249]).
std::string dds_ports(int domain) {
  const int lo = 7400 + 250 * domain;
  return std::to_string(lo) + ":" + std::to_string(lo + 249);
}

// A skipped case: ctest's SKIP_RETURN_CODE 77 (tests/integration/CMakeLists.txt), said why.
[[noreturn]] void skip(const std::string& why) {
  std::fprintf(stderr, "SKIPPED: %s\n", why.c_str());
  std::fflush(stderr);
  std::_Exit(77);
}

}  // namespace

TEST_CASE(
    "two daemons: B's followers of A's leader fly the mission as one daemon does, and hold "
    "then land when A is killed") {
  const std::vector<std::pair<std::string, std::string>> env = {{"CYCLONEDDS_URI", kLoopbackUri}};
  std::map<std::string, double> one;
  {  // one daemon, four drones: the reference figures
    Lab lab("natnet", env, false, true, four_drones);
    INFO("skeind log:\n" << lab.daemon->err());
    REQUIRE(lab.ctl("start --formation v4 --trajectory circle") == 0);
    REQUIRE(lab.wait_state("flying", 60s));
    one = measure(lab.gt());
    REQUIRE(lab.ctl("stop") == 0);
    CHECK(lab.wait_state("idle", 60s));
  }
  INFO("one daemon: " << figures(one));

  TwoDaemons two_labs;
  Lab& lab = two_labs.lab;
  const std::string& b_sock = two_labs.b_sock;
  // B refuses a start of its own: its drones take off when the leader does.
  CHECK(skein::itest::run(kBin + "/skeinctl --socket '" + b_sock + "' start 2>&1").first != 0);

  two_labs.fly();
  const auto two = measure(lab.gt());
  INFO("two daemons: " << figures(two));
  WARN("formation error RMS, one daemon: " << figures(one) << "| two daemons: " << figures(two));
  for (const auto& [name, e] : one) {
    CAPTURE(name);
    CHECK(std::abs(two.at(name) - e) <= 0.02);
  }

  lab.daemon->signal(SIGKILL);  // A dies mid-flight: its share stops
  two_labs.b_holds_then_lands();
  lab.daemon.reset();  // already dead: nothing to stop
}

// A true traffic cut (was: A frozen with SIGSTOP, which stopped A's own drones too). The whole
// lab in the test's own network namespace; in flight, iptables drops every UDP packet to the DDS
// domain's ports (INPUT: an OUTPUT drop would give the senders EPERM). Drone (Tello 8889/8890)
// and mocap (NatNet 1510/1511) traffic pass: B's drones hold, then land (rule 5, the share is
// stale); A, alive and unaware, flies on: its leader and follower stay in formation.
TEST_CASE(
    "two daemons: the DDS traffic cut (iptables in a namespace) - B holds then lands, A flies on") {
  if (const std::string no = private_netns(); !no.empty()) skip("the DDS traffic cut " + no);
  TwoDaemons two_labs;
  Lab& lab = two_labs.lab;
  two_labs.fly();
  std::this_thread::sleep_for(6s);  // the form-up and the circle's ramp-in
  const std::string rule = "INPUT -p udp --dport " + dds_ports(kDomain) + " -j DROP";
  REQUIRE(skein::itest::run("iptables -A " + rule + " 2>&1").first == 0);
  const std::size_t cut_row = gt_rows(lab.gt());
  two_labs.b_holds_then_lands(false);
  // A flew on all along: flying, both its drones tracked, in formation (ground truth).
  CHECK(state_of(lab.sock()) == "flying");
  const auto a = status_of(lab.sock());
  for (const auto& d : a["drones"]) {
    CAPTURE(d.dump());
    CHECK(d.value("link", "") == "ok");
    CHECK((d.value("mode", "") == "track" || d.value("mode", "") == "form"));
  }
  const auto rows = skein::itest::read_gt(lab.gt());
  for (const char* n : {"uav1", "uav2"}) {
    CAPTURE(n);
    REQUIRE(!rows.at(n).empty());
    CHECK(rows.at(n).back().motor != "landed");
    CHECK(rows.at(n).back().z > 0.5);
  }
  const double uav2 = formation_rms(lab.gt(), cut_row, gt_rows(lab.gt())).at("uav2");
  WARN("A's follower uav2 after the cut: formation error RMS " << uav2 << " m");
  CHECK(uav2 < 0.05);
  // The cut undone, A still flying: B's drones stay down (no rejoin of that flight on their
  // own).
  REQUIRE(skein::itest::run("iptables -D " + rule + " 2>&1").first == 0);
  std::this_thread::sleep_for(3s);
  const auto after = skein::itest::read_gt(lab.gt());
  for (const char* n : {"uav3", "uav4"}) {
    CAPTURE(n);
    CHECK(after.at(n).back().motor == "landed");
    CHECK(after.at(n).back().z < 0.05);
  }
  // B stopped (SIGTERM) with the cut in place again: it exits, cleanly, within a bound. (Was a
  // hang in dds_delete: Cyclone's receive threads each waited for a wake-up packet to their own
  // port, which the rule drops; one receive thread, woken without the network, and a teardown
  // deadline, skein::dds::kTeardownTimeout_s, bound it now.)
  REQUIRE(skein::itest::run("iptables -A " + rule + " 2>&1").first == 0);
  std::this_thread::sleep_for(1s);
  const auto t_term = std::chrono::steady_clock::now();
  two_labs.b->signal(SIGTERM);
  const int b_rc = two_labs.b->wait_exit(15s);
  const double took =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_term).count();
  WARN("B under the cut: exit " << b_rc << " " << took << " s after SIGTERM");
  CHECK(b_rc == 0);
  CHECK(took < 1.0 + skein::dds::kTeardownTimeout_s);
  // Cyclone's own teardown returned (the deadline is the fallback, not the way out).
  CHECK(two_labs.b->err().find("has not returned after") == std::string::npos);
  REQUIRE(skein::itest::run("iptables -D " + rule + " 2>&1").first == 0);
  REQUIRE(lab.ctl("stop") == 0);
  CHECK(lab.wait_state("idle", 60s));
}

// A late join: B started while A already flies. B's drones take off where they stand, climb,
// form up on A's flying leader, and fly in their slots (ground truth, within 0.05 m).
TEST_CASE("two daemons: B started while A flies joins - its drones form up on A's leader") {
  TwoDaemons two_labs(false);
  Lab& lab = two_labs.lab;
  two_labs.fly();
  std::this_thread::sleep_for(4s);  // A on its circle
  two_labs.start_b();
  INFO("B's log:\n" << two_labs.b->err());
  CHECK(wait_until([&] { return state_of(two_labs.b_sock) == "flying"; }, 60s, 250ms));
  CHECK(status_of(two_labs.b_sock).value("formation", "") == "v4");
  const auto err = measure(lab.gt());
  WARN("late join, formation error RMS: " << figures(err));
  for (const char* n : {"uav3", "uav4"}) {
    CAPTURE(n);
    CHECK(err.at(n) <= 0.05);
  }
  REQUIRE(lab.ctl("stop") == 0);
  CHECK(wait_until(
      [&] { return state_of(two_labs.b_sock) == "idle" || state_of(two_labs.b_sock) == "landed"; },
      60s, 250ms));
  CHECK(lab.wait_state("idle", 60s));
}

// A formation switch across daemons: A (the authority) plans one assignment over its uav2 and
// B's uav3, uav4, B acknowledges, both fly the paths from one start. Ground truth: the followers
// keep the min separation from each other throughout, and each ends within 0.05 m of a column
// slot (each its own). B's own `formation` is refused, naming A's daemon.
TEST_CASE("two daemons: A's formation switch moves A's and B's followers, B's own is refused") {
  TwoDaemons two_labs(true, true);
  Lab& lab = two_labs.lab;
  two_labs.fly("hover");
  // Both daemons' form-up paths end first (each status' formup_left_s 0). B's may end well
  // after A's: a B drone slow to take off (seen under load: 20 s) makes B's form-up start late
  // and run long (12 s), and B takes no switch while it flies it (A refuses one then, saying
  // so: "follower daemon b is still forming up"). A fixed sleep here was why A's switch
  // timed out waiting for B's ack once in ~8 runs under ctest -j2.
  const auto formed = [](const std::string& sock) {
    const auto s = status_of(sock);
    return s.contains("formup_left_s") && s["formup_left_s"].is_number() &&
           s["formup_left_s"].get<double>() == 0.0;
  };
  CHECK(wait_until([&] { return formed(lab.sock()) && formed(two_labs.b_sock); }, 40s, 100ms));
  std::this_thread::sleep_for(2s);  // settled on the slots
  const auto [brc, bout] =
      skein::itest::run(kBin + "/skeinctl --socket '" + two_labs.b_sock + "' formation v4 2>&1");
  CHECK(brc != 0);
  CHECK(bout.find("send it to daemon a") != std::string::npos);
  const std::size_t from = gt_rows(lab.gt());
  const auto [rc, out] =
      skein::itest::run(kBin + "/skeinctl --socket '" + lab.sock() + "' formation col 2>&1");
  INFO("skeinctl formation col: " << out << "\nA's log:\n"
                                  << lab.daemon->err() << "\nB's log:\n"
                                  << two_labs.b->err() << "\nevents (A's, then B's):\n"
                                  << skein::itest::run("cat " + lab.dir / "flights" +
                                                       "/*/events.csv " + lab.dir / "flights-b" +
                                                       "/*/events.csv 2>&1")
                                         .second
                                  << "\nthe form-up's geometry (ground truth):\n"
                                  << start_geometry(lab.gt()));
  WARN("A's form-up events:\n"
       << formup_events(lab.dir / "flights") << "B's form-up events:\n"
       << formup_events(lab.dir / "flights-b"));
  REQUIRE(rc == 0);
  CHECK(out.find("across 2 daemons") != std::string::npos);
  std::this_thread::sleep_for(9s);  // the switch (3 s and its lead) and settling
  const auto rows = skein::itest::read_gt(lab.gt());
  std::size_t to = static_cast<std::size_t>(-1);  // the rows read, not a later count of them
  for (const auto& [name, r] : rows) to = std::min(to, r.size());
  const char* names[] = {"uav2", "uav3", "uav4"};
  double min_d = 1e9;
  for (std::size_t k = from; k < to; ++k)
    for (int i = 0; i < 3; ++i)
      for (int j = i + 1; j < 3; ++j) {
        const auto& a = rows.at(names[i])[k];
        const auto& b = rows.at(names[j])[k];
        min_d = std::min(min_d, std::sqrt((a.x - b.x) * (a.x - b.x) + (a.y - b.y) * (a.y - b.y) +
                                          (a.z - b.z) * (a.z - b.z)));
      }
  WARN("cross-daemon switch: min pairwise follower distance " << min_d << " m over " << to - from
                                                              << " rows");
  CHECK(min_d >= 0.5);  // safety.min_separation_m of config/sim.yaml
  const auto& L = rows.at("uav1").back();
  std::set<std::size_t> taken;
  for (const char* n : names) {
    const auto& F = rows.at(n).back();
    const double dx = F.x - L.x, dy = F.y - L.y;
    const double lx = std::cos(L.yaw) * dx + std::sin(L.yaw) * dy;
    const double ly = -std::sin(L.yaw) * dx + std::cos(L.yaw) * dy;
    double best = 1e9;
    std::size_t at = 0;
    for (std::size_t k = 0; k < kColumn.size(); ++k) {
      const double e = std::hypot(lx - kColumn[k].first, ly - kColumn[k].second);
      if (e < best) {
        best = e;
        at = k;
      }
    }
    CAPTURE(n, lx, ly, best);
    CHECK(best < 0.05);
    taken.insert(at);
  }
  CHECK(taken.size() == 3);
  CHECK(status_of(lab.sock()).value("formation", "") == "col");
  REQUIRE(lab.ctl("stop") == 0);
  CHECK(wait_until([&] { return state_of(two_labs.b_sock) != "flying"; }, 10s, 100ms));
}
