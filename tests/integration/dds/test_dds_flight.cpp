// End to end over DDS (issue 15): skein-sim and skeind (built with Cyclone DDS, `dds:` on) on
// loopback, read and driven by a plain Cyclone participant built from the same IDL
// (idl/skein_ros.idl), no ROS. Each test has its own DDS domain id and the loopback-only
// CYCLONEDDS_URI (never any other interface); skeind gets the same URI, and its config adds
// dds.interface lo and dds.peers 127.0.0.1 to it (the merge skeind does).
#include <catch2/catch.hpp>

#include <dds/dds.h>
#include <dds/ddsi/ddsi_serdata.h>
#include <time.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "../lab.hpp"
#include "skein/dds/loopback.hpp"
#include "skein_ros.h"

using namespace std::chrono_literals;
using skein::itest::Lab;
using skein::itest::wait_until;

namespace {

const char* const kLoopbackUri = skein::dds::kLoopbackCycloneUri;

// The `dds:` section a test flies with (config/sim.yaml's, without it: lab.hpp strips it).
std::function<void(std::string&)> with_dds(int domain) {
  return [domain](std::string& y) {
    y += "\ndds:\n  enabled: true\n  namespace: /skein\n  domain: " + std::to_string(domain) +
         "\n  interface: lo\n  peers: [127.0.0.1]\n  reference_timeout_s: 0.5\n";
  };
}

std::vector<std::pair<std::string, std::string>> dds_env() {
  return {{"CYCLONEDDS_URI", kLoopbackUri}};
}

// The test's own Cyclone participant on `domain`, loopback only.
struct Participant {
  explicit Participant(int domain) {
    dom = dds_create_domain(static_cast<dds_domainid_t>(domain), kLoopbackUri);
    REQUIRE(dom > 0);
    pp = dds_create_participant(static_cast<dds_domainid_t>(domain), nullptr, nullptr);
    REQUIRE(pp > 0);
  }
  ~Participant() {
    dds_delete(pp);
    dds_delete(dom);
  }
  dds_entity_t reader(const dds_topic_descriptor_t* desc, const char* name, int depth = 1) {
    const dds_entity_t t = dds_create_topic(pp, desc, name, nullptr, nullptr);
    REQUIRE(t > 0);
    dds_qos_t* q = dds_create_qos();
    dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, depth);
    const dds_entity_t r = dds_create_reader(pp, t, q, nullptr);
    dds_delete_qos(q);
    REQUIRE(r > 0);
    return r;
  }
  dds_entity_t dom = 0, pp = 0;
};

// The latest valid sample of a reader into `out` (a generated struct; its strings are copied
// out by the caller before the next take). True if one came.
template <class T, class F>
bool take_latest(dds_entity_t reader, F&& use) {
  void* samples[16] = {};
  dds_sample_info_t infos[16];
  const dds_return_t n = dds_take(reader, samples, infos, 16, 16);
  bool got = false;
  for (dds_return_t k = n - 1; k >= 0 && !got; --k)
    if (infos[k].valid_data) {
      use(*static_cast<const T*>(samples[k]));
      got = true;
    }
  if (n > 0) dds_return_loan(reader, samples, n);
  return got;
}

// Every remote endpoint's (topic, type) from a builtin topic (publications or subscriptions).
std::map<std::string, std::string> endpoints(dds_entity_t reader) {
  std::map<std::string, std::string> out;
  void* samples[64] = {};
  dds_sample_info_t infos[64];
  const dds_return_t n = dds_read(reader, samples, infos, 64, 64);
  for (dds_return_t k = 0; k < n; ++k)
    if (infos[k].valid_data) {
      const auto* e = static_cast<const dds_builtintopic_endpoint_t*>(samples[k]);
      out[e->topic_name] = e->type_name;
    }
  if (n > 0) dds_return_loan(reader, samples, n);
  return out;
}

std::int64_t realtime_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

}  // namespace

TEST_CASE(
    "dds: the flight on ROS 2-compatible topics - names and types and XCDR1 and poses against "
    "truth") {
  Lab lab("natnet", dds_env(), false, true, with_dds(41));
  INFO("skeind log:\n" << lab.daemon->err());
  Participant p(41);
  const dds_entity_t pubs =
      dds_create_reader(p.pp, DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, nullptr);
  const dds_entity_t subs =
      dds_create_reader(p.pp, DDS_BUILTIN_TOPIC_DCPSSUBSCRIPTION, nullptr, nullptr);
  REQUIRE(pubs > 0);
  REQUIRE(subs > 0);

  // The topics and type names skeind's writers and reader announce (discovery data: what a ROS
  // node matches on).
  const std::map<std::string, std::string> want_pubs = {
      {"rt/skein/uav1/pose", "geometry_msgs::msg::dds_::PoseStamped_"},
      {"rt/skein/uav3/pose", "geometry_msgs::msg::dds_::PoseStamped_"},
      {"rt/skein/uav2/setpoint", "geometry_msgs::msg::dds_::PoseStamped_"},
      {"rt/skein/uav2/battery", "sensor_msgs::msg::dds_::BatteryState_"},
      {"rt/tf", "tf2_msgs::msg::dds_::TFMessage_"},
      {"rt/skein/status", "skein_msgs::msg::dds_::FleetStatus_"}};
  std::map<std::string, std::string> got_pubs, got_subs;
  const bool announced = wait_until(
      [&] {
        got_pubs = endpoints(pubs);
        got_subs = endpoints(subs);
        for (const auto& [t, ty] : want_pubs)
          if (!got_pubs.count(t)) return false;
        return got_subs.count("rt/skein/leader/reference") > 0;
      },
      20s, 200ms);
  REQUIRE(announced);
  for (const auto& [t, ty] : want_pubs) CHECK(got_pubs[t] == ty);
  // Cyclone's own threads at the bridge thread's nice (5), not beside the frame -> rc chain's
  // nice-0 threads (issue 15); the chain's own threads untouched. Within the bridge's second pass
  // (a second into its thread: Cyclone's threads name themselves when they first run).
  {
    std::map<std::string, int> nice;
    const std::string task = "/proc/" + std::to_string(lab.daemon->pid()) + "/task";
    auto read_nice = [&] {
      nice.clear();
      for (const auto& e : std::filesystem::directory_iterator(task)) {
        std::ifstream c(e.path() / "comm"), st(e.path() / "stat");
        std::string name, stat;
        std::getline(c, name);
        std::getline(st, stat);
        const auto close = stat.rfind(')');
        if (close == std::string::npos || close + 2 > stat.size()) continue;  // gone meanwhile
        std::istringstream f(stat.substr(close + 2));
        std::string field;
        int k = 3;  // the field after "(comm)"; field 19 is the nice value
        while (k <= 19 && f >> field) ++k;
        if (k == 20) nice[name] = std::stoi(field);
      }
      for (const char* t : {"gc", "tev", "recv", "dq.builtins", "skein-dds"})
        if (nice.count(t) != 1 || nice[t] != 5) return false;
      return true;
    };
    wait_until(read_nice, 5s, 100ms);
    INFO("threads: " << nice.size());
    for (const char* t : {"gc", "tev", "recv", "dq.builtins", "skein-dds"}) {
      INFO(t);
      REQUIRE(nice.count(t) == 1);
      CHECK(nice[t] == 5);
    }
    CHECK(nice["skein-loop"] == 0);
    CHECK(nice["skein-mocap"] == 0);
  }
  CHECK(got_subs["rt/skein/leader/reference"] == "geometry_msgs::msg::dds_::PoseStamped_");

  const dds_entity_t pose =
      p.reader(&geometry_msgs_msg_dds__PoseStamped__desc, "rt/skein/uav2/pose");
  const dds_entity_t raw =
      p.reader(&geometry_msgs_msg_dds__PoseStamped__desc, "rt/skein/uav1/pose");
  const dds_entity_t tf = p.reader(&tf2_msgs_msg_dds__TFMessage__desc, "rt/tf");
  const dds_entity_t status = p.reader(&skein_msgs_msg_dds__FleetStatus__desc, "rt/skein/status");
  const dds_entity_t battery =
      p.reader(&sensor_msgs_msg_dds__BatteryState__desc, "rt/skein/uav2/battery");
  char tname[128] = {};
  REQUIRE(dds_get_type_name(dds_get_topic(pose), tname, sizeof tname) >= 0);
  CHECK(std::string(tname) == "geometry_msgs::msg::dds_::PoseStamped_");

  REQUIRE(lab.ctl("start") == 0);
  REQUIRE(lab.wait_state("flying", 60s));
  std::this_thread::sleep_for(3s);  // hovering in the triangle

  // The encapsulation of a serialized sample: XCDR1, little endian (00 01 00 00).
  unsigned char head[4] = {9, 9, 9, 9};
  const bool cdr = wait_until(
      [&] {
        ddsi_serdata* sd[4] = {};
        dds_sample_info_t infos[4];
        const dds_return_t n = dds_takecdr(raw, sd, 4, infos, DDS_ANY_STATE);
        bool got = false;
        for (dds_return_t k = 0; k < n; ++k) {
          if (!got && infos[k].valid_data && ddsi_serdata_size(sd[k]) >= 4) {
            ddsi_serdata_to_ser(sd[k], 0, 4, head);
            got = true;
          }
          ddsi_serdata_unref(sd[k]);
        }
        return got;
      },
      5s, 50ms);
  REQUIRE(cdr);
  CHECK(head[0] == 0x00);
  CHECK(head[1] == 0x01);
  CHECK(head[2] == 0x00);
  CHECK(head[3] == 0x00);

  // uav2's pose against the sim's ground truth at the same moment (hovering: slow motion).
  geometry_msgs_msg_dds__PoseStamped_ m{};
  std::string frame;
  const bool got_pose = wait_until(
      [&] {
        return take_latest<geometry_msgs_msg_dds__PoseStamped_>(pose, [&](const auto& s) {
          m = s;
          frame = s.header.frame_id;
        });
      },
      5s, 20ms);
  REQUIRE(got_pose);
  const std::int64_t now = realtime_ns();
  const auto gt = skein::itest::read_gt(lab.gt()).at("uav2").back();
  const std::int64_t stamp =
      static_cast<std::int64_t>(m.header.stamp.sec) * 1'000'000'000 + m.header.stamp.nanosec;
  INFO("pose " << m.pose.position.x << " " << m.pose.position.y << " " << m.pose.position.z
               << " truth " << gt.x << " " << gt.y << " " << gt.z);
  CHECK(frame == "world");
  CHECK(std::abs(now - stamp) < 1'000'000'000);  // the capture time, on the realtime clock
  CHECK(std::abs(m.pose.position.x - gt.x) < 0.05);
  CHECK(std::abs(m.pose.position.y - gt.y) < 0.05);
  CHECK(std::abs(m.pose.position.z - gt.z) < 0.05);
  CHECK(gt.z > 0.5);  // airborne: the comparison is not of two zeros
  const double yaw = std::atan2(2.0 * (m.pose.orientation.w * m.pose.orientation.z +
                                       m.pose.orientation.x * m.pose.orientation.y),
                                1.0 - 2.0 * (m.pose.orientation.y * m.pose.orientation.y +
                                             m.pose.orientation.z * m.pose.orientation.z));
  CHECK(std::abs(std::remainder(yaw - gt.yaw, 2 * M_PI)) < 0.05);

  // /tf: world -> each drone.
  std::set<std::string> children;
  wait_until(
      [&] {
        take_latest<tf2_msgs_msg_dds__TFMessage_>(tf, [&](const auto& s) {
          for (std::uint32_t k = 0; k < s.transforms._length; ++k) {
            CHECK(std::string(s.transforms._buffer[k].header.frame_id) == "world");
            children.insert(s.transforms._buffer[k].child_frame_id);
          }
        });
        return children.size() == 3;
      },
      5s, 20ms);
  CHECK(children == std::set<std::string>{"uav1", "uav2", "uav3"});

  // The fleet status and a battery.
  std::string state, trajectory, source;
  std::uint32_t ndrones = 0;
  std::string leader;
  CHECK(wait_until(
      [&] {
        return take_latest<skein_msgs_msg_dds__FleetStatus_>(status, [&](const auto& s) {
          source = s.source;
          state = s.state;
          trajectory = s.trajectory;
          ndrones = s.drones._length;
          for (std::uint32_t k = 0; k < s.drones._length; ++k)
            if (s.drones._buffer[k].leader) leader = s.drones._buffer[k].name;
        });
      },
      5s, 50ms));
  CHECK(source == "skeind");  // the sender's dds.daemon_id (its default here)
  CHECK(state == "flying");
  CHECK(trajectory == "hover");
  CHECK(ndrones == 3);
  CHECK(leader == "uav1");
  float pct = -1;
  CHECK(wait_until(
      [&] {
        return take_latest<sensor_msgs_msg_dds__BatteryState_>(
            battery, [&](const auto& s) { pct = s.percentage; });
      },
      5s, 50ms));
  CHECK(pct > 0.0F);
  CHECK(pct <= 1.0F);

  REQUIRE(lab.ctl("stop") == 0);
  REQUIRE(lab.wait_state("idle", 60s));
}

TEST_CASE(
    "dds: an external PoseStamped leads the fleet - when it stops the fleet holds then lands") {
  Lab lab("natnet", dds_env(), false, true, with_dds(42));
  INFO("skeind log:\n" << lab.daemon->err());
  Participant p(42);
  const dds_entity_t topic = dds_create_topic(p.pp, &geometry_msgs_msg_dds__PoseStamped__desc,
                                              "rt/skein/leader/reference", nullptr, nullptr);
  REQUIRE(topic > 0);
  const dds_entity_t w = dds_create_writer(p.pp, topic, nullptr, nullptr);
  REQUIRE(w > 0);

  REQUIRE(lab.ctl("start") == 0);
  REQUIRE(lab.wait_state("flying", 60s));
  // A reference 0.8 m to +x and 0.2 m up from the hover point, yaw 0, at 20 Hz.
  std::atomic<bool> publishing{true};
  std::thread pub([&] {
    char frame[] = "world";
    while (publishing.load()) {
      geometry_msgs_msg_dds__PoseStamped_ m{};
      const std::int64_t now = realtime_ns();
      m.header.stamp.sec = static_cast<std::int32_t>(now / 1'000'000'000);
      m.header.stamp.nanosec = static_cast<std::uint32_t>(now % 1'000'000'000);
      m.header.frame_id = frame;
      m.pose.position = {0.8, 0.0, 1.2};
      m.pose.orientation = {0, 0, 0, 1};
      dds_write(w, &m);
      std::this_thread::sleep_for(50ms);
    }
  });
  struct Join {
    std::atomic<bool>& flag;
    std::thread& t;
    ~Join() {
      flag.store(false);
      if (t.joinable()) t.join();
    }
  } join{publishing, pub};

  REQUIRE(lab.ctl("trajectory external") == 0);
  CHECK(lab.status()["trajectory"] == "external");
  // A new trajectory forms up at its start first (the leader already flies the reference).
  CHECK(lab.wait_state("flying", 20s));
  double err = 1e9;
  const bool reached = wait_until(
      [&] {
        const auto L = skein::itest::read_gt(lab.gt()).at("uav1").back();
        err = std::hypot(L.x - 0.8, L.y - 0.0, L.z - 1.2);
        return err < 0.1;
      },
      20s, 250ms);
  INFO("leader's distance to the reference: " << err << "\n" << lab.gt_summary());
  REQUIRE(reached);
  REQUIRE(lab.state() == "flying");
  CHECK(lab.slot_error("triangle") < 0.3);  // the followers came along in their slots

  // The reference stops: after reference_timeout_s the fleet holds (like a lost leader), and
  // after the mocap loss's grace (leader_land_timeout_s - leader_hold_timeout_s) it lands.
  publishing.store(false);
  pub.join();
  CHECK(lab.wait_state("holding", 5s));
  const auto held = skein::itest::read_gt(lab.gt()).at("uav1").back();
  CHECK(held.z > 0.8);  // held in the air first
  const bool landed = wait_until(
      [&] {
        const std::string s = lab.state();
        return s == "landing" || s == "landed" || s == "idle";
      },
      10s, 100ms);
  CHECK(landed);
  CHECK(wait_until([&] { return lab.all_landed_in_gt(); }, 30s));
  INFO(lab.gt_summary());
}

namespace {

// How far the leader's ground truth may be from the Path at the same moment (m). The path moves
// at 0.2 m/s and the leader lags it by the law's tracking delay (a few tenths of a second: a
// few cm) plus the ground-truth file's age when read; measured 0.061 m worst over 28 samples on
// the 2-core machine at load ~10. 0.15 m leaves that room for a loaded run, and is far below the
// 0.8 m legs: a leader that ignored the stamps (or the Path) would miss by tenths of a metre.
constexpr double kPathTolerance_m = 0.15;

// The leader's Path of the test: (x, y, z, yaw) at `dt` s after the start (realtime).
struct Leg {
  double dt, x, y, z, yaw;
};

// The path sampled at `t_ns` (realtime): linear between the legs (yaw left out: the legs keep
// it at 0), the first before it starts, the last after it ends.
void path_at(const std::vector<Leg>& legs, std::int64_t t0_ns, std::int64_t t_ns, double& x,
             double& y, double& z) {
  const double t = static_cast<double>(t_ns - t0_ns) * 1e-9;
  const Leg* a = &legs.front();
  const Leg* b = &legs.front();
  for (std::size_t k = 0; k + 1 < legs.size(); ++k)
    if (t >= legs[k].dt) a = &legs[k], b = &legs[k + 1];
  const double f = b->dt > a->dt ? std::clamp((t - a->dt) / (b->dt - a->dt), 0.0, 1.0) : 0.0;
  x = a->x + f * (b->x - a->x);
  y = a->y + f * (b->y - a->y);
  z = a->z + f * (b->z - a->z);
}

}  // namespace

TEST_CASE(
    "dds: an external nav_msgs Path leads the fleet - when it ends the fleet holds then lands") {
  Lab lab("natnet", dds_env(), false, true, with_dds(51));
  INFO("skeind log:\n" << lab.daemon->err());
  Participant p(51);
  const dds_entity_t topic = dds_create_topic(p.pp, &nav_msgs_msg_dds__Path__desc,
                                              "rt/skein/leader/path", nullptr, nullptr);
  REQUIRE(topic > 0);
  const dds_entity_t w = dds_create_writer(p.pp, topic, nullptr, nullptr);
  REQUIRE(w > 0);
  const dds_entity_t subs =
      dds_create_reader(p.pp, DDS_BUILTIN_TOPIC_DCPSSUBSCRIPTION, nullptr, nullptr);
  std::map<std::string, std::string> got_subs;
  REQUIRE(wait_until(
      [&] {
        got_subs = endpoints(subs);
        return got_subs.count("rt/skein/leader/path") > 0;
      },
      20s, 200ms));
  CHECK(got_subs["rt/skein/leader/path"] == "nav_msgs::msg::dds_::Path_");

  REQUIRE(lab.ctl("start") == 0);
  REQUIRE(lab.wait_state("flying", 60s));

  // From the hover point (0, 0, 1) out to +x, then +y and up, at 0.2 m/s, 12 s in all; each leg
  // is sent as 0.5 s poses (25 of them), stamped with when the leader should be there.
  const std::vector<Leg> legs = {
      {3.0, 0.0, 0.0, 1.0, 0.0}, {7.0, 0.8, 0.0, 1.0, 0.0}, {12.0, 0.8, 0.8, 1.4, 0.0}};
  const std::int64_t t0 = realtime_ns();
  char frame[] = "world";
  std::vector<geometry_msgs_msg_dds__PoseStamped_> poses;
  for (double dt = 3.0; dt <= 12.0 + 1e-9; dt += 0.5) {
    geometry_msgs_msg_dds__PoseStamped_ ps{};
    const std::int64_t t = t0 + static_cast<std::int64_t>(dt * 1e9);
    ps.header.stamp.sec = static_cast<std::int32_t>(t / 1'000'000'000);
    ps.header.stamp.nanosec = static_cast<std::uint32_t>(t % 1'000'000'000);
    ps.header.frame_id = frame;
    path_at(legs, t0, t, ps.pose.position.x, ps.pose.position.y, ps.pose.position.z);
    ps.pose.orientation = {0, 0, 0, 1};
    poses.push_back(ps);
  }
  nav_msgs_msg_dds__Path_ path{};
  path.header.stamp.sec = static_cast<std::int32_t>(t0 / 1'000'000'000);
  path.header.stamp.nanosec = static_cast<std::uint32_t>(t0 % 1'000'000'000);
  path.header.frame_id = frame;
  path.poses._length = static_cast<std::uint32_t>(poses.size());
  path.poses._maximum = path.poses._length;
  path.poses._buffer = poses.data();
  path.poses._release = false;
  // A latched publisher would send it once; best-effort here: twice, 0.2 s apart (the same Path
  // again replaces it with itself).
  REQUIRE(dds_write(w, &path) == DDS_RETCODE_OK);
  std::this_thread::sleep_for(200ms);
  REQUIRE(dds_write(w, &path) == DDS_RETCODE_OK);

  REQUIRE(lab.ctl("trajectory external") == 0);
  CHECK(lab.status()["trajectory"] == "external");
  CHECK(lab.wait_state("flying", 20s));

  // While the path runs, the leader's ground truth against the path at the same moment.
  double worst = 0.0;
  int samples = 0;
  while (realtime_ns() < t0 + 12'000'000'000) {
    const auto L = skein::itest::read_gt(lab.gt()).at("uav1").back();
    const std::int64_t now = realtime_ns();
    double x, y, z;
    path_at(legs, t0, now, x, y, z);
    if (now > t0 + 4'000'000'000) {  // under way (past the first pose)
      worst = std::max(worst, std::hypot(L.x - x, L.y - y, L.z - z));
      ++samples;
    }
    std::this_thread::sleep_for(250ms);
  }
  INFO("worst distance to the path while it ran: " << worst << " m over " << samples << " samples\n"
                                                   << lab.gt_summary());
  CHECK(samples > 10);
  CHECK(worst < kPathTolerance_m);
  CHECK(lab.state() == "flying");

  // The path's last stamp is past: reference_timeout_s (0.5 s) later the fleet holds, near
  // the last pose, then it lands after the mocap loss's grace.
  CHECK(lab.wait_state("holding", 5s));
  const auto held = skein::itest::read_gt(lab.gt()).at("uav1").back();
  CHECK(std::hypot(held.x - 0.8, held.y - 0.8, held.z - 1.4) < kPathTolerance_m);
  const bool landed = wait_until(
      [&] {
        const std::string s = lab.state();
        return s == "landing" || s == "landed" || s == "idle";
      },
      10s, 100ms);
  CHECK(landed);
  CHECK(wait_until([&] { return lab.all_landed_in_gt(); }, 30s));
  INFO(lab.gt_summary());
}
