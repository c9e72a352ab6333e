// Records <-> ROS messages (see messages.hpp).
#include "skein/dds/messages.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>

#include "skein/core/geometry.hpp"
#include "skein/core/names.hpp"
#include "skein/dds/names.hpp"

namespace skein::dds {

namespace {

char* world() noexcept {
  return const_cast<char*>(kWorldFrame);  // the C type's string field is char*; never written
}

// The header of a message in the world frame.
void header(std_msgs_msg_dds__Header_& h, std::int64_t real_ns) noexcept {
  h.stamp = ros_time(real_ns);
  h.frame_id = world();
}

char* text(const char* s) noexcept {
  return const_cast<char*>(s);
}

}  // namespace

RosTime ros_time(std::int64_t realtime_ns) noexcept {
  RosTime t;
  std::int64_t sec = realtime_ns / 1'000'000'000;
  std::int64_t ns = realtime_ns % 1'000'000'000;
  if (ns < 0) {
    ns += 1'000'000'000;
    --sec;
  }
  t.sec = static_cast<std::int32_t>(sec);
  t.nanosec = static_cast<std::uint32_t>(ns);
  return t;
}

std::int64_t from_ros_time(const RosTime& t) noexcept {
  return static_cast<std::int64_t>(t.sec) * 1'000'000'000 + static_cast<std::int64_t>(t.nanosec);
}

void fill_pose(PoseStamped& m, const mocap::BodySample& s, std::int64_t mono_to_real_ns) noexcept {
  header(m.header, s.capture_ns + mono_to_real_ns);
  m.pose.position = {s.x, s.y, s.z};
  m.pose.orientation = {s.qx, s.qy, s.qz, s.qw};
}

void fill_setpoint(PoseStamped& m, const daemon::DroneRecord& r, std::int64_t real_ns) noexcept {
  header(m.header, real_ns);
  m.pose.position = {r.setpoint[0], r.setpoint[1], r.setpoint[2]};
  const core::Quat q = core::quat_from_yaw(r.setpoint_yaw);
  m.pose.orientation = {q.x(), q.y(), q.z(), q.w()};
}

void fill_transform(TransformStamped& t, const mocap::BodySample& s, const char* child,
                    std::int64_t mono_to_real_ns) noexcept {
  header(t.header, s.capture_ns + mono_to_real_ns);
  t.child_frame_id = text(child);
  t.transform.translation = {s.x, s.y, s.z};
  t.transform.rotation = {s.qx, s.qy, s.qz, s.qw};
}

void fill_battery(BatteryState& b, const daemon::DroneRecord& r, std::int64_t real_ns) noexcept {
  constexpr float nan = std::numeric_limits<float>::quiet_NaN();
  std::memset(&b, 0, sizeof b);
  header(b.header, real_ns);
  b.voltage = nan;
  b.temperature = nan;
  b.current = nan;
  b.charge = nan;
  b.capacity = nan;
  b.design_capacity = nan;
  b.percentage = r.battery >= 0 ? static_cast<float>(r.battery) / 100.0F : nan;
  b.power_supply_status = 0;      // POWER_SUPPLY_STATUS_UNKNOWN
  b.power_supply_health = 0;      // POWER_SUPPLY_HEALTH_UNKNOWN
  b.power_supply_technology = 2;  // POWER_SUPPLY_TECHNOLOGY_LIPO (the Tello's pack)
  b.present = r.battery >= 0;
  b.location = text("");
  b.serial_number = text(r.serial);
}

void fill_status(FleetStatusMsg& m, std::vector<DroneStatusMsg>& drones,
                 const daemon::FleetView& fleet, const std::vector<daemon::DroneRecord>& records,
                 const std::vector<std::string>& names, std::int64_t real_ns,
                 const char* source) noexcept {
  header(m.header, real_ns);
  m.source = text(source);
  m.state = text(core::to_string(static_cast<core::FleetState>(fleet.state)));
  m.formation = text(fleet.formation);
  m.trajectory = text(fleet.trajectory);
  m.trajectory_time = fleet.trajectory_time;
  m.tick = fleet.tick;
  const std::size_t n = std::min(drones.size(), std::min(records.size(), names.size()));
  for (std::size_t i = 0; i < n; ++i) {
    const daemon::DroneRecord& r = records[i];
    DroneStatusMsg& d = drones[i];
    d.name = text(names[i].c_str());
    d.leader = r.leader;
    d.mode = text(core::to_string(r.mode));
    d.reason = text(core::to_string(r.reason));
    d.link = text(core::to_string(r.link));
    d.retired = r.retired;
    d.pose_ok = r.pose_ok;
    d.battery = static_cast<std::int8_t>(r.battery < -1 ? -1 : (r.battery > 100 ? 100 : r.battery));
    d.mocap_age = r.mocap_age_s;
    d.formation_error = r.formation_error;
  }
  m.drones._maximum = static_cast<std::uint32_t>(n);
  m.drones._length = static_cast<std::uint32_t>(n);
  m.drones._buffer = drones.data();
  m.drones._release = false;
}

namespace {

// A reference's frame: "world" or empty (Skein's world frame, Z up). False and `why` otherwise.
bool world_frame(const std_msgs_msg_dds__Header_& h, std::string& why) {
  const char* frame = h.frame_id != nullptr ? h.frame_id : "";
  if (*frame == '\0' || std::strcmp(frame, kWorldFrame) == 0) return true;
  why = std::string("frame_id '") + frame + "' is not '" + kWorldFrame + "'";
  return false;
}

// A pose's position and yaw (its orientation normalised). False and `why` for non-finite numbers
// or a zero orientation.
bool pose_reference(const geometry_msgs_msg_dds__Pose_& pose, double& x, double& y, double& z,
                    double& yaw, std::string& why) {
  const auto& p = pose.position;
  const auto& o = pose.orientation;
  const core::Quat q(o.w, o.x, o.y, o.z);
  const double qn = q.norm();
  if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z) || !std::isfinite(qn) ||
      qn < 1e-6) {
    why = "non-finite position or a zero/non-finite orientation";
    return false;
  }
  x = p.x;
  y = p.y;
  z = p.z;
  yaw = core::yaw_of(q.normalized());
  return true;
}

}  // namespace

std::optional<core::ReferenceSample> reference_from(const PoseStamped& m, std::int64_t receive_ns,
                                                    std::string& why) {
  core::ReferenceSample r;
  if (!world_frame(m.header, why) || !pose_reference(m.pose, r.x, r.y, r.z, r.yaw, why))
    return std::nullopt;
  r.receive_ns = receive_ns;
  return r;
}

bool path_from(const PathMsg& m, std::int64_t receive_ns, std::int64_t mono_to_real_ns,
               core::ReferencePath& out, std::string& why) {
  if (!world_frame(m.header, why)) return false;
  const std::uint32_t n = m.poses._length;
  if (n == 0 || m.poses._buffer == nullptr) {
    why = "the path has no poses";
    return false;
  }
  if (n > core::kMaxPathPoses) {
    why = std::to_string(n) + " poses, more than the cap of " + std::to_string(core::kMaxPathPoses);
    return false;
  }
  for (std::uint32_t k = 0; k < n; ++k) {
    const PoseStamped& ps = m.poses._buffer[k];
    core::PathPose& q = out.poses[k];
    std::string what;
    if (!world_frame(ps.header, what) || !pose_reference(ps.pose, q.x, q.y, q.z, q.yaw, what)) {
      why = "pose " + std::to_string(k) + ": " + what;
      return false;
    }
    const std::int64_t stamp = from_ros_time(ps.header.stamp);
    if (stamp == 0) {
      why = "pose " + std::to_string(k) +
            " has a zero stamp (a Path is a timed reference: stamp every pose with when the "
            "leader should be there)";
      return false;
    }
    q.t_ns = stamp - mono_to_real_ns;
  }
  out.count = n;
  out.receive_ns = receive_ns;
  if (const char* bad = core::validate_path(out)) {
    why = bad;
    return false;
  }
  return true;
}

namespace {

skein_msgs_msg_dds__Slot_ slot_msg(const core::Slot& s) noexcept {
  return {s.lx, s.ly, s.dz, s.dyaw};
}
core::Slot slot_of(const skein_msgs_msg_dds__Slot_& m) noexcept {
  return core::Slot{m.lx, m.ly, m.dz, m.dyaw};
}
// A name into a fixed field: false when missing or too long.
template <std::size_t N>
bool copy_name(char (&dst)[N], const char* src) noexcept {
  if (src == nullptr || *src == '\0' || std::strlen(src) >= N) return false;
  std::snprintf(dst, N, "%s", src);
  return true;
}

}  // namespace

namespace {

// n follower drones into `out` (kept for the write) and the sequence `seq` over it.
template <class Seq>
void drones_msg(const core::FollowerDrone* d, std::size_t n, std::vector<FollowerDroneMsg>& out,
                Seq& seq) {
  out.resize(std::min(n, core::kMaxDaemonDrones));
  for (std::size_t i = 0; i < out.size(); ++i) {
    out[i].name = text(d[i].name);
    out[i].lx = d[i].lx;
    out[i].ly = d[i].ly;
    out[i].dz = d[i].dz;
    out[i].slot = slot_msg(d[i].slot);
    out[i].active = d[i].active;
    out[i].airborne = d[i].airborne;
  }
  seq._maximum = static_cast<std::uint32_t>(out.size());
  seq._length = static_cast<std::uint32_t>(out.size());
  seq._buffer = out.data();
  seq._release = false;
}

// A received sequence of follower drones into d[0..n). False: `why` names what is wrong
// ("<what> has 17 drones: at most 16", a name missing or too long, non-finite values).
template <class Seq>
bool drones_from(const Seq& seq, core::FollowerDrone* d, std::size_t& n, const char* what,
                 std::string& why) {
  if (seq._length > core::kMaxDaemonDrones) {
    why = std::string(what) + " has " + std::to_string(seq._length) + " drones: at most " +
          std::to_string(core::kMaxDaemonDrones);
    return false;
  }
  n = seq._length;
  for (std::size_t i = 0; i < n; ++i) {
    const FollowerDroneMsg& m = seq._buffer[i];
    core::FollowerDrone& o = d[i];
    if (!copy_name(o.name, m.name)) {
      why = "follower drone " + std::to_string(i + 1) + ": name missing or too long";
      return false;
    }
    o.lx = m.lx;
    o.ly = m.ly;
    o.dz = m.dz;
    o.slot = slot_of(m.slot);
    o.active = m.active;
    o.airborne = m.airborne;
    if (!std::isfinite(o.lx) || !std::isfinite(o.ly) || !std::isfinite(o.dz) ||
        !std::isfinite(o.slot.lx) || !std::isfinite(o.slot.ly) || !std::isfinite(o.slot.dz) ||
        !std::isfinite(o.slot.dyaw)) {
      why = std::string("follower drone ") + o.name + ": non-finite position or slot";
      return false;
    }
  }
  return true;
}

}  // namespace

namespace {

// The share; its followers part from `f` into `out` (f null: none, out untouched).
void share_msg(LeaderShareMsg& m, const ShareSource& src, std::vector<SwitchPathMsg>& paths,
               const core::FollowerSample* f, std::vector<FollowerDroneMsg>* out) {
  const mocap::BodySample& s = src.pose;
  const std::int64_t capture = s.capture_ns != 0 ? s.capture_ns : s.receive_ns;
  header(m.header, capture + src.mono_to_real_ns);
  m.source = text(src.daemon_id);
  m.seq = src.seq;
  m.leader = text(src.leader);
  m.position.x = s.x;
  m.position.y = s.y;
  m.position.z = s.z;
  m.yaw = core::yaw_of(core::Quat(s.qw, s.qx, s.qy, s.qz));
  m.velocity.x = src.record.velocity[0];
  m.velocity.y = src.record.velocity[1];
  m.velocity.z = src.record.velocity[2];
  m.acceleration.x = src.acceleration[0];
  m.acceleration.y = src.acceleration[1];
  m.acceleration.z = src.acceleration[2];
  m.trajectory_time = src.fleet.trajectory_time;
  m.formation = text(src.fleet.formation);
  m.state = text(core::to_string(static_cast<core::FleetState>(src.fleet.state)));
  m.flight = text(core::to_string(src.record.flight));
  m.leader_tracked = src.record.pose_ok && s.valid && capture != 0;
  m.age_at_send_ns = capture != 0 ? src.send_ns - capture : 0;
  m.capture_monotonic_ns = capture;
  const core::SharedSwitch& sw = src.sw;
  paths.resize(std::min(sw.n, core::kMaxSharedDrones));
  for (std::size_t k = 0; k < paths.size(); ++k) {
    SwitchPathMsg& p = paths[k];
    const core::SlotPath& q = sw.path[k];
    p.drone = text(sw.name[k]);
    p.start = slot_msg(q.start);
    p.target = slot_msg(q.end);
    p.delay = q.delay;
    p.duration = q.duration;
    p.bump = q.bump;
    p.bump_ramp = q.bump_ramp;
  }
  m.switch_id = sw.id;
  m.switch_formation = text(sw.formation);
  m.switch_paths._maximum = static_cast<std::uint32_t>(paths.size());
  m.switch_paths._length = static_cast<std::uint32_t>(paths.size());
  m.switch_paths._buffer = paths.data();
  m.switch_paths._release = false;
  m.switch_duration = sw.total_duration_s;
  m.switch_go = sw.go;
  m.switch_start_offset =
      sw.go && capture != 0 ? sw.start_s - static_cast<double>(capture) * 1e-9 : 0.0;
  m.switch_formup = sw.formup;
  m.followers = {};
  if (f != nullptr && out != nullptr) drones_msg(f->drone, f->n, *out, m.followers);
  m.followers_total = f != nullptr && out != nullptr ? f->total : 0;
}

}  // namespace

void fill_share(LeaderShareMsg& m, const ShareSource& src, std::vector<SwitchPathMsg>& paths) {
  share_msg(m, src, paths, nullptr, nullptr);
}

void fill_share(LeaderShareMsg& m, const ShareSource& src, std::vector<SwitchPathMsg>& paths,
                std::vector<FollowerDroneMsg>& followers) {
  share_msg(m, src, paths, src.followers, &followers);
}

namespace {

// The share's switch part into `sw`. False: `why` says what is wrong (sw half filled).
bool switch_from(const LeaderShareMsg& m, core::SharedSwitch& sw, std::string& why) {
  if (m.switch_paths._length > core::kMaxSharedDrones) {
    why = "the switch has " + std::to_string(m.switch_paths._length) + " paths: at most " +
          std::to_string(core::kMaxSharedDrones);
    return false;
  }
  sw.id = m.switch_id;
  if (!copy_name(sw.formation, m.switch_formation)) {
    why = "the switch's formation name is missing or too long";
    return false;
  }
  sw.n = m.switch_paths._length;
  for (std::size_t k = 0; k < sw.n; ++k) {
    const SwitchPathMsg& p = m.switch_paths._buffer[k];
    if (!copy_name(sw.name[k], p.drone)) {
      why = "switch path " + std::to_string(k + 1) + ": drone name missing or too long";
      return false;
    }
    sw.path[k].start = slot_of(p.start);
    sw.path[k].end = slot_of(p.target);
    sw.path[k].delay = p.delay;
    sw.path[k].duration = p.duration;
    sw.path[k].bump = p.bump;
    sw.path[k].bump_ramp = p.bump_ramp;
  }
  sw.total_duration_s = m.switch_duration;
  sw.go = m.switch_go;
  sw.start_offset_s = m.switch_start_offset;
  sw.formup = m.switch_formup;
  return true;
}

}  // namespace

std::optional<core::RemoteLeaderSample> remote_leader_from(const LeaderShareMsg& m,
                                                           const std::string& want_leader,
                                                           std::int64_t receive_ns,
                                                           std::string& why,
                                                           std::string* switch_why) {
  if (switch_why != nullptr) switch_why->clear();
  const char* leader = m.leader != nullptr ? m.leader : "";
  if (want_leader != leader) {
    why = std::string("the share is of leader '") + leader + "', not dds.remote_leader '" +
          want_leader + "'";
    return std::nullopt;
  }
  const auto state = core::parse(core::kFleetStateNames, m.state != nullptr ? m.state : "");
  if (!state) {
    why = std::string("unknown fleet state '") + (m.state != nullptr ? m.state : "") + "'";
    return std::nullopt;
  }
  const double v[] = {m.position.x,     m.position.y,     m.position.z,     m.yaw,
                      m.velocity.x,     m.velocity.y,     m.velocity.z,     m.acceleration.x,
                      m.acceleration.y, m.acceleration.z, m.trajectory_time};
  for (const double x : v)
    if (!std::isfinite(x)) {
      why = "non-finite position, yaw, velocity, acceleration or trajectory time";
      return std::nullopt;
    }
  core::RemoteLeaderSample r;
  r.position[0] = m.position.x;
  r.position[1] = m.position.y;
  r.position[2] = m.position.z;
  r.yaw = m.yaw;
  r.velocity[0] = m.velocity.x;
  r.velocity[1] = m.velocity.y;
  r.velocity[2] = m.velocity.z;
  r.acceleration[0] = m.acceleration.x;
  r.acceleration[1] = m.acceleration.y;
  r.acceleration[2] = m.acceleration.z;
  r.trajectory_time = m.trajectory_time;
  r.fleet = *state;
  const auto flight = core::parse(core::kFlightStatusNames, m.flight != nullptr ? m.flight : "");
  if (!flight) {
    why = std::string("unknown flight status '") + (m.flight != nullptr ? m.flight : "") + "'";
    return std::nullopt;
  }
  r.flight = *flight;
  r.leader_tracked = m.leader_tracked;
  std::snprintf(r.formation, sizeof r.formation, "%s", m.formation != nullptr ? m.formation : "");
  r.age_at_send_ns = m.age_at_send_ns;
  r.source_capture_ns = m.capture_monotonic_ns;
  r.receive_ns = receive_ns;
  r.seq = m.seq;
  std::snprintf(r.source, sizeof r.source, "%s", m.source != nullptr ? m.source : "");
  if (m.switch_id != 0) {  // the values are checked by core::check_shared_switch in B's loop
    std::string bad;
    if (!switch_from(m, r.sw, bad)) {
      r.sw = core::SharedSwitch{};  // only the switch is dropped: the leader stays
      if (switch_why != nullptr) *switch_why = bad;
    }
  } else {
    r.sw.formup = m.switch_formup;  // id 0: the mark (the sender plans the form-up)
  }
  if (!drones_from(m.followers, r.follower, r.n_followers, "the share's followers", why))
    return std::nullopt;
  r.followers_total = m.followers_total;
  return r;
}

void fill_follower_state(FollowerStateMsg& m, const core::FollowerSample& f,
                         std::vector<FollowerDroneMsg>& drones, std::int64_t tick_ns,
                         std::int64_t send_ns, std::int64_t mono_to_real_ns) {
  header(m.header, tick_ns + mono_to_real_ns);
  m.source = text(f.daemon_id);
  m.seq = f.seq;
  drones_msg(f.drone, f.n, drones, m.drones);
  m.switch_ack = f.switch_ack;
  m.age_at_send_ns = send_ns - tick_ns;
  m.formup_wait = f.formup_wait;
  m.formup_left_s = f.formup_left_s;
  m.formup_held = f.formup_held;
}

std::optional<core::FollowerSample> follower_state_from(const FollowerStateMsg& m,
                                                        std::int64_t receive_ns, std::string& why) {
  core::FollowerSample f;
  if (!copy_name(f.daemon_id, m.source)) {
    why = "the follower state's source (daemon_id) is missing or too long";
    return std::nullopt;
  }
  f.seq = m.seq;
  if (!drones_from(m.drones, f.drone, f.n, "the follower state", why)) return std::nullopt;
  if (!(m.formup_left_s >= 0 && m.formup_left_s <= core::kMaxFormupLeft_s)) {
    why = "the follower state's form-up time left is not in [0, " +
          std::to_string(static_cast<int>(core::kMaxFormupLeft_s)) + "] s";
    return std::nullopt;
  }
  f.switch_ack = m.switch_ack;
  f.formup_wait = m.formup_wait;
  f.formup_left_s = m.formup_left_s;
  f.formup_held = m.formup_held;
  f.age_at_send_ns = m.age_at_send_ns;
  f.receive_ns = receive_ns;
  return f;
}

}  // namespace skein::dds
