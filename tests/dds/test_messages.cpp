// Records as ROS messages, and a received PoseStamped as the loop's reference.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "skein/core/geometry.hpp"
#include "skein/dds/messages.hpp"

using namespace skein;
using namespace skein::dds;

TEST_CASE("dds messages: a ROS time from realtime ns, and back") {
  const RosTime t = ros_time(1'700'000'000'123'456'789LL);
  CHECK(t.sec == 1'700'000'000);
  CHECK(t.nanosec == 123'456'789U);
  CHECK(from_ros_time(t) == 1'700'000'000'123'456'789LL);
}

TEST_CASE("dds messages: a PoseStamped from a mocap sample, stamped with its capture time") {
  mocap::BodySample s;
  s.x = 1.5;
  s.y = -0.25;
  s.z = 1.0;
  const core::Quat q = core::quat_from_yaw(0.3);
  s.qx = q.x();
  s.qy = q.y();
  s.qz = q.z();
  s.qw = q.w();
  s.capture_ns = 5'000'000'000;  // CLOCK_MONOTONIC
  s.receive_ns = 5'004'000'000;
  const std::int64_t offset = 1'700'000'000'000'000'000LL;  // realtime - monotonic
  PoseStamped m{};
  fill_pose(m, s, offset);
  CHECK(from_ros_time(m.header.stamp) == s.capture_ns + offset);
  CHECK(std::strcmp(m.header.frame_id, "world") == 0);
  CHECK(m.pose.position.x == 1.5);
  CHECK(m.pose.position.y == -0.25);
  CHECK(m.pose.position.z == 1.0);
  CHECK(m.pose.orientation.w == Approx(q.w()));
  CHECK(m.pose.orientation.z == Approx(q.z()));
  TransformStamped t{};
  fill_transform(t, s, "uav2", offset);
  CHECK(std::strcmp(t.child_frame_id, "uav2") == 0);
  CHECK(t.transform.translation.x == 1.5);
  CHECK(from_ros_time(t.header.stamp) == s.capture_ns + offset);
}

TEST_CASE("dds messages: the set-point and battery from a drone record") {
  daemon::DroneRecord r;
  r.setpoint[0] = 0.5;
  r.setpoint[1] = 0.6;
  r.setpoint[2] = 1.1;
  r.setpoint_yaw = -0.4;
  r.battery = 87;
  std::strcpy(r.serial, "0TQDG2KEDB1234");
  PoseStamped sp{};
  fill_setpoint(sp, r, 42);
  CHECK(sp.pose.position.z == 1.1);
  const core::Quat q(sp.pose.orientation.w, sp.pose.orientation.x, sp.pose.orientation.y,
                     sp.pose.orientation.z);
  CHECK(core::yaw_of(q) == Approx(-0.4));
  BatteryState b;
  fill_battery(b, r, 42);
  CHECK(b.percentage == Approx(0.87F));
  CHECK(b.present);
  CHECK(std::isnan(b.voltage));
  CHECK(std::strcmp(b.serial_number, "0TQDG2KEDB1234") == 0);
  r.battery = -1;
  fill_battery(b, r, 42);
  CHECK(std::isnan(b.percentage));
  CHECK_FALSE(b.present);
}

TEST_CASE("dds messages: the fleet status names every state") {
  daemon::FleetView f;
  f.state = static_cast<std::uint8_t>(core::FleetState::flying);
  std::strcpy(f.formation, "triangle");
  std::strcpy(f.trajectory, "external");
  f.tick = 77;
  std::vector<daemon::DroneRecord> recs(2);
  recs[0].leader = true;
  recs[0].mode = core::DroneMode::track;
  recs[1].mode = core::DroneMode::form;
  recs[1].formation_error = 0.05;
  recs[1].battery = 55;
  std::vector<DroneStatusMsg> drones(2);
  const std::vector<std::string> names = {"uav1", "uav2"};
  FleetStatusMsg m{};
  fill_status(m, drones, f, recs, names, 0, "lab-b");
  CHECK(std::string(m.source) == "lab-b");  // which daemon sent it (several share <ns>/status)
  CHECK(std::string(m.state) == "flying");
  CHECK(std::string(m.trajectory) == "external");
  CHECK(m.tick == 77);
  REQUIRE(m.drones._length == 2);
  CHECK(std::string(m.drones._buffer[0].name) == "uav1");
  CHECK(m.drones._buffer[0].leader);
  CHECK(std::string(m.drones._buffer[0].mode) == "track");
  CHECK(std::string(m.drones._buffer[1].mode) == "form");
  CHECK(m.drones._buffer[1].battery == 55);
  CHECK(m.drones._buffer[1].formation_error == 0.05);
}

TEST_CASE("dds messages: a received PoseStamped becomes the reference, another frame is refused") {
  PoseStamped m{};
  char world[] = "world";
  m.header.frame_id = world;
  m.pose.position = {0.8, -0.2, 1.3};
  const core::Quat q = core::quat_from_yaw(1.0);
  m.pose.orientation = {2 * q.x(), 2 * q.y(), 2 * q.z(), 2 * q.w()};  // not normalised
  std::string why;
  const auto r = reference_from(m, 123, why);
  REQUIRE(r);
  CHECK(r->x == 0.8);
  CHECK(r->z == 1.3);
  CHECK(r->yaw == Approx(1.0));
  CHECK(r->receive_ns == 123);
  char empty[] = "";
  m.header.frame_id = empty;  // unset: Skein's world
  CHECK(reference_from(m, 1, why));
  char map[] = "map";
  m.header.frame_id = map;
  CHECK_FALSE(reference_from(m, 1, why));
  CHECK(why.find("'map'") != std::string::npos);
  m.header.frame_id = world;
  m.pose.orientation = {0, 0, 0, 0};
  CHECK_FALSE(reference_from(m, 1, why));
}

TEST_CASE("dds messages: the leader share from A's views, and back into B's sample") {
  ShareSource src;
  src.daemon_id = "lab-a";
  src.leader = "uav1";
  src.seq = 42;
  const core::Quat q = core::quat_from_yaw(-0.7);
  src.pose.x = 0.5;
  src.pose.y = 1.25;
  src.pose.z = 1.0;
  src.pose.qx = q.x();
  src.pose.qy = q.y();
  src.pose.qz = q.z();
  src.pose.qw = q.w();
  src.pose.valid = true;
  src.pose.capture_ns = 7'000'000'000;
  src.pose.receive_ns = 7'002'000'000;
  src.record.pose_ok = true;
  src.record.flight = core::FlightStatus::flying;
  src.record.velocity[0] = 0.3;
  src.record.velocity[2] = -0.1;
  src.fleet.state = static_cast<std::uint8_t>(core::FleetState::switching);
  std::strcpy(src.fleet.formation, "column");
  src.fleet.trajectory_time = 12.5;
  src.acceleration[1] = 0.25;
  src.send_ns = 7'015'000'000;  // 15 ms after the capture
  src.mono_to_real_ns = 1'700'000'000'000'000'000LL;
  LeaderShareMsg m{};
  std::vector<SwitchPathMsg> paths;
  fill_share(m, src, paths);
  CHECK(std::strcmp(m.source, "lab-a") == 0);
  CHECK(std::strcmp(m.leader, "uav1") == 0);
  CHECK(std::strcmp(m.state, "switching") == 0);
  CHECK(std::strcmp(m.formation, "column") == 0);
  CHECK(from_ros_time(m.header.stamp) == src.pose.capture_ns + src.mono_to_real_ns);
  CHECK(m.age_at_send_ns == 15'000'000);
  CHECK(m.capture_monotonic_ns == 7'000'000'000);
  CHECK(m.yaw == Approx(-0.7));
  CHECK(std::strcmp(m.flight, "flying") == 0);
  CHECK(m.leader_tracked);

  std::string why;
  const auto r = remote_leader_from(m, "uav1", 9'000'000'000, why);
  REQUIRE(r);
  CHECK(r->position[1] == 1.25);
  CHECK(r->velocity[0] == 0.3);
  CHECK(r->velocity[2] == -0.1);
  CHECK(r->acceleration[1] == 0.25);
  CHECK(r->yaw == Approx(-0.7));
  CHECK(r->fleet == core::FleetState::switching);
  CHECK(std::strcmp(r->formation, "column") == 0);
  CHECK(r->trajectory_time == 12.5);
  CHECK(r->seq == 42);
  CHECK(r->flight == core::FlightStatus::flying);
  CHECK(r->receive_ns == 9'000'000'000);
  CHECK(core::remote_sample_time(*r) == Approx(8.985));  // B's arrival - 15 ms
  CHECK(r->source_capture_ns == 7'000'000'000);

  CHECK_FALSE(remote_leader_from(m, "uav9", 1, why));
  CHECK(why.find("not dds.remote_leader 'uav9'") != std::string::npos);
  LeaderShareMsg bad = m;
  bad.state = const_cast<char*>("cruising");
  CHECK_FALSE(remote_leader_from(bad, "uav1", 1, why));
  CHECK(why.find("unknown fleet state 'cruising'") != std::string::npos);
  bad = m;
  bad.velocity.y = std::nan("");
  CHECK_FALSE(remote_leader_from(bad, "uav1", 1, why));
  CHECK(why.find("non-finite") != std::string::npos);

  src.record.flight = core::FlightStatus::landed;
  src.record.pose_ok = false;  // A has no fresh pose of its leader
  fill_share(m, src, paths);
  CHECK(std::strcmp(m.flight, "landed") == 0);
  CHECK_FALSE(m.leader_tracked);
}

namespace {
// A Path of `n` poses in frame `frame`, pose k at x = k, stamped 10 s + k s (realtime).
struct PathFixture {
  std::vector<PoseStamped> poses;
  PathMsg m{};
  explicit PathFixture(std::size_t n, char* frame) : poses(n) {
    const core::Quat q = core::quat_from_yaw(0.4);
    for (std::size_t k = 0; k < n; ++k) {
      PoseStamped& p = poses[k];
      p.header.stamp = ros_time(static_cast<std::int64_t>(10 + k) * 1'000'000'000);
      p.header.frame_id = frame;
      p.pose.position = {static_cast<double>(k), 0.5, 1.0};
      p.pose.orientation = {q.x(), q.y(), q.z(), q.w()};
    }
    m.header.frame_id = frame;
    m.poses._length = static_cast<std::uint32_t>(n);
    m.poses._maximum = static_cast<std::uint32_t>(n);
    m.poses._buffer = poses.data();
    m.poses._release = false;
  }
};
// A leader share's source from lab-a's uav1: identity pose captured at 7 s, sent 10 ms later.
ShareSource share_source(core::FleetState state) {
  ShareSource src;
  src.daemon_id = "lab-a";
  src.leader = "uav1";
  src.pose.qw = 1;
  src.pose.valid = true;
  src.pose.capture_ns = 7'000'000'000;
  src.send_ns = 7'010'000'000;
  src.fleet.state = static_cast<std::uint8_t>(state);
  return src;
}
}  // namespace

TEST_CASE("dds messages: a received Path as the loop's timed reference") {
  char world[] = "world";
  char empty[] = "";
  char map[] = "map";
  auto out = std::make_unique<core::ReferencePath>();
  std::string why;
  {
    PathFixture f(3, world);
    const std::int64_t offset = 4'000'000'000;  // realtime - monotonic
    REQUIRE(path_from(f.m, 77, offset, *out, why));
    CHECK(out->count == 3);
    CHECK(out->receive_ns == 77);
    CHECK(out->poses[2].x == 2.0);
    CHECK(out->poses[2].y == 0.5);
    CHECK(out->poses[1].yaw == Approx(0.4));
    CHECK(out->poses[0].t_ns == 6'000'000'000);  // 10 s realtime = 6 s monotonic
    CHECK(out->poses[2].t_ns == 8'000'000'000);
  }
  {
    PathFixture f(2, empty);  // unset frames: Skein's world
    CHECK(path_from(f.m, 1, 0, *out, why));
  }
  {
    PathFixture f(2, world);
    f.m.header.frame_id = map;
    CHECK_FALSE(path_from(f.m, 1, 0, *out, why));
    CHECK(why.find("'map'") != std::string::npos);
    f.m.header.frame_id = world;
    f.poses[1].header.frame_id = map;  // one pose in another frame
    CHECK_FALSE(path_from(f.m, 1, 0, *out, why));
    CHECK(why.find("pose 1") != std::string::npos);
  }
  {
    PathFixture f(0, world);
    CHECK_FALSE(path_from(f.m, 1, 0, *out, why));
    CHECK(why.find("no poses") != std::string::npos);
  }
  {
    PathFixture f(core::kMaxPathPoses, world);  // the cap itself is accepted
    CHECK(path_from(f.m, 1, 0, *out, why));
    CHECK(out->count == core::kMaxPathPoses);
  }
  {
    PathFixture f(core::kMaxPathPoses + 1, world);
    CHECK_FALSE(path_from(f.m, 1, 0, *out, why));
    CHECK(why.find("cap") != std::string::npos);
  }
  {
    PathFixture f(3, world);
    f.poses[1].header.stamp = {0, 0};
    CHECK_FALSE(path_from(f.m, 1, 0, *out, why));
    CHECK(why.find("zero stamp") != std::string::npos);
  }
  {
    PathFixture f(3, world);
    f.poses[2].header.stamp = f.poses[1].header.stamp;  // duplicate
    CHECK_FALSE(path_from(f.m, 1, 0, *out, why));
    CHECK(why.find("strictly increase") != std::string::npos);
  }
  {
    PathFixture f(3, world);
    f.poses[0].pose.position.z = std::nan("");
    CHECK_FALSE(path_from(f.m, 1, 0, *out, why));
    CHECK(why.find("pose 0") != std::string::npos);
    f.poses[0].pose.position.z = 1.0;
    f.poses[2].pose.orientation = {0, 0, 0, 0};
    CHECK_FALSE(path_from(f.m, 1, 0, *out, why));
  }
}

TEST_CASE("dds messages: a shared switch in the leader share, and back into B's sample") {
  ShareSource src = share_source(core::FleetState::switching);
  core::SharedSwitch& sw = src.sw;
  sw.id = 3;
  std::strcpy(sw.formation, "wide");
  sw.n = 2;
  std::strcpy(sw.name[0], "uav3");
  std::strcpy(sw.name[1], "uav4");
  sw.path[0].start = core::Slot{-1, 1, 0, 0};
  sw.path[0].end = core::Slot{-2, 0, 0.1, 0.2};
  sw.path[0].duration = 3.0;
  sw.path[1].delay = 0.5;
  sw.path[1].bump = 0.4;
  sw.path[1].bump_ramp = 0.25;
  sw.total_duration_s = 3.5;
  sw.go = true;
  sw.start_s = 7.3;  // 0.3 s after the capture
  sw.formup = true;
  LeaderShareMsg m{};
  std::vector<SwitchPathMsg> paths;
  fill_share(m, src, paths);
  CHECK(m.switch_id == 3);
  CHECK(std::strcmp(m.switch_formation, "wide") == 0);
  REQUIRE(m.switch_paths._length == 2);
  CHECK(std::strcmp(m.switch_paths._buffer[1].drone, "uav4") == 0);
  CHECK(m.switch_go);
  CHECK(m.switch_start_offset == Approx(0.3));
  CHECK(m.switch_formup);
  std::string why;
  const auto r = remote_leader_from(m, "uav1", 9'000'000'000, why);
  REQUIRE(r);
  CHECK(std::strcmp(r->source, "lab-a") == 0);
  CHECK(r->sw.id == 3);
  CHECK(r->sw.n == 2);
  CHECK(std::strcmp(r->sw.name[0], "uav3") == 0);
  CHECK(r->sw.path[0].end.dz == 0.1);
  CHECK(r->sw.path[0].end.dyaw == 0.2);
  CHECK(r->sw.path[1].delay == 0.5);
  CHECK(r->sw.path[1].bump == 0.4);
  CHECK(r->sw.path[1].bump_ramp == 0.25);
  CHECK(r->sw.total_duration_s == 3.5);
  CHECK(r->sw.go);
  CHECK(r->sw.formup);
  CHECK(core::shared_start_time(*r) == Approx(9.0 - 0.01 + 0.3));  // on B's clock
  // A path without a drone name, too many paths, no formation name: only the switch is dropped
  // (id 0), the share (B's leader) is kept, the reason in switch_why.
  std::string sw_why;
  LeaderShareMsg bad = m;
  std::vector<SwitchPathMsg> bad_paths(paths);
  bad_paths[0].drone = const_cast<char*>("");
  bad.switch_paths._buffer = bad_paths.data();
  auto kept = remote_leader_from(bad, "uav1", 1, why, &sw_why);
  REQUIRE(kept);
  CHECK(kept->sw.id == 0);
  CHECK_FALSE(kept->sw.formup);  // dropped whole: no mark either
  CHECK(kept->sw.n == 0);
  CHECK(std::strcmp(kept->source, "lab-a") == 0);
  CHECK(sw_why == "switch path 1: drone name missing or too long");
  bad = m;
  bad.switch_paths._length = core::kMaxSharedDrones + 1;
  kept = remote_leader_from(bad, "uav1", 1, why, &sw_why);
  REQUIRE(kept);
  CHECK(kept->sw.id == 0);
  CHECK(sw_why.find("at most 32") != std::string::npos);
  bad = m;
  bad.switch_formation = nullptr;
  kept = remote_leader_from(bad, "uav1", 1, why, &sw_why);
  REQUIRE(kept);
  CHECK(kept->sw.id == 0);
  CHECK(sw_why == "the switch's formation name is missing or too long");
  kept = remote_leader_from(m, "uav1", 1, why, &sw_why);  // a good one clears it
  REQUIRE(kept);
  CHECK(kept->sw.id == 3);
  CHECK(sw_why.empty());
  // No switch: none in the sample.
  src.sw = core::SharedSwitch{};
  fill_share(m, src, paths);
  CHECK(m.switch_id == 0);
  CHECK(m.switch_paths._length == 0);
  const auto none = remote_leader_from(m, "uav1", 1, why);
  REQUIRE(none);
  CHECK(none->sw.id == 0);
}

TEST_CASE("dds messages: a follower daemon's state, and back into A's sample") {
  core::FollowerSample f;
  std::strcpy(f.daemon_id, "lab-b");
  f.n = 2;
  std::strcpy(f.drone[0].name, "uav3");
  std::strcpy(f.drone[1].name, "uav4");
  f.drone[1].lx = -2.0;
  f.drone[1].ly = 0.5;
  f.drone[1].dz = 0.1;
  f.drone[1].slot = core::Slot{-2, 0.5, 0, 0};
  f.drone[1].active = true;
  f.drone[0].airborne = true;  // retired, landing: not active, still in the air
  f.switch_ack = 4;
  f.formup_wait = true;
  f.formup_left_s = 2.5;
  FollowerStateMsg m{};
  std::vector<FollowerDroneMsg> drones;
  fill_follower_state(m, f, drones, 5'000'000'000, 5'004'000'000, 1'000'000'000);
  CHECK(std::strcmp(m.source, "lab-b") == 0);
  CHECK(m.age_at_send_ns == 4'000'000);
  CHECK(from_ros_time(m.header.stamp) == 6'000'000'000);
  REQUIRE(m.drones._length == 2);
  std::string why;
  const auto r = follower_state_from(m, 8'000'000'000, why);
  REQUIRE(r);
  CHECK(std::strcmp(r->daemon_id, "lab-b") == 0);
  CHECK(r->n == 2);
  CHECK(std::strcmp(r->drone[1].name, "uav4") == 0);
  CHECK(r->drone[1].lx == -2.0);
  CHECK(r->drone[1].slot.ly == 0.5);
  CHECK(r->drone[1].active);
  CHECK_FALSE(r->drone[0].active);
  CHECK(r->drone[0].airborne);
  CHECK_FALSE(r->drone[1].airborne);
  CHECK(r->switch_ack == 4);
  CHECK(r->formup_wait);
  CHECK(m.formup_wait);
  CHECK(r->formup_left_s == 2.5);
  CHECK_FALSE(r->formup_held);
  CHECK(core::follower_sample_time(*r) == Approx(7.996));
  // Its drones held where they are (a late join's conflict): carried, A refuses switches.
  f.formup_wait = false;
  f.formup_held = true;
  fill_follower_state(m, f, drones, 5'000'000'000, 5'004'000'000, 1'000'000'000);
  CHECK(m.formup_held);
  const auto held = follower_state_from(m, 8'000'000'000, why);
  REQUIRE(held);
  CHECK(held->formup_held);
  CHECK_FALSE(held->formup_wait);
  FollowerStateMsg bad = m;
  std::vector<FollowerDroneMsg> bd(drones);
  bd[1].dz = std::nan("");
  bad.drones._buffer = bd.data();
  CHECK_FALSE(follower_state_from(bad, 1, why));
  CHECK(why == "follower drone uav4: non-finite position or slot");
  bad = m;
  bad.source = const_cast<char*>("");
  CHECK_FALSE(follower_state_from(bad, 1, why));
  bad = m;
  bad.drones._length = core::kMaxDaemonDrones + 1;
  CHECK_FALSE(follower_state_from(bad, 1, why));
  for (const double left : {-0.1, std::nan(""), core::kMaxFormupLeft_s + 1}) {
    CAPTURE(left);
    bad = m;
    bad.formup_left_s = left;
    CHECK_FALSE(follower_state_from(bad, 1, why));
    CHECK(why == "the follower state's form-up time left is not in [0, 600] s");
  }
}

TEST_CASE("dds messages: the form-up mark (switch id 0, formup) crosses alone") {
  ShareSource src = share_source(core::FleetState::taking_off);
  src.sw.formup = true;  // id 0: A plans this flight's form-up
  LeaderShareMsg m{};
  std::vector<SwitchPathMsg> paths;
  fill_share(m, src, paths);
  CHECK(m.switch_id == 0);
  CHECK(m.switch_formup);
  std::string why;
  auto r = remote_leader_from(m, "uav1", 9'000'000'000, why);
  REQUIRE(r);
  CHECK(r->sw.id == 0);
  CHECK(r->sw.formup);
  m.switch_formup = false;
  r = remote_leader_from(m, "uav1", 9'000'000'000, why);
  REQUIRE(r);
  CHECK_FALSE(r->sw.formup);
}

TEST_CASE("dds messages: the leader share carries the sender's own followers, checked") {
  ShareSource src = share_source(core::FleetState::flying);
  core::FollowerSample own;
  own.n = 2;
  std::strcpy(own.drone[0].name, "uav1");  // the leader: listed, not active
  std::strcpy(own.drone[1].name, "uav2");
  own.drone[1].lx = -0.8;
  own.drone[1].ly = 0.9;
  own.drone[1].dz = 0.05;
  own.drone[1].slot = core::Slot{-0.9, 0.9, 0, 0};
  own.drone[1].active = true;
  own.total = 40;  // it flies 40: the share carries only these
  src.followers = &own;
  LeaderShareMsg m{};
  std::vector<SwitchPathMsg> paths;
  std::vector<FollowerDroneMsg> followers;
  fill_share(m, src, paths, followers);
  REQUIRE(m.followers._length == 2);
  std::string why;
  auto r = remote_leader_from(m, "uav1", 9'000'000'000, why);
  REQUIRE(r);
  REQUIRE(r->n_followers == 2);
  CHECK(m.followers_total == 40);
  CHECK(r->followers_total == 40);
  CHECK_FALSE(r->follower[0].active);
  CHECK(std::string(r->follower[1].name) == "uav2");
  CHECK(r->follower[1].lx == -0.8);
  CHECK(r->follower[1].ly == 0.9);
  CHECK(r->follower[1].dz == 0.05);
  CHECK(r->follower[1].slot.lx == -0.9);
  CHECK(r->follower[1].active);
  // The three-argument form sends none.
  LeaderShareMsg bare{};
  fill_share(bare, src, paths);
  CHECK(bare.followers._length == 0);
  r = remote_leader_from(bare, "uav1", 9'000'000'000, why);
  REQUIRE(r);
  CHECK(r->n_followers == 0);
  CHECK(bare.followers_total == 0);
  CHECK(r->followers_total == 0);
  // A follower's non-finite value, or too many: the share is refused, naming it.
  std::vector<FollowerDroneMsg> bad(followers);
  bad[1].ly = std::nan("");
  LeaderShareMsg b = m;
  b.followers._buffer = bad.data();
  CHECK_FALSE(remote_leader_from(b, "uav1", 9'000'000'000, why));
  CHECK(why == "follower drone uav2: non-finite position or slot");
  b = m;
  b.followers._length = core::kMaxDaemonDrones + 1;
  CHECK_FALSE(remote_leader_from(b, "uav1", 9'000'000'000, why));
  CHECK(why == "the share's followers has 17 drones: at most 16");
}
