// A tiny deterministic lab for ControlStep tests: kinematic drones that obey rc (a right, b
// forward, c up, d clockwise) and the supervisor's actions, a fake clock, and a config built in
// code. No threads, no sockets.
#pragma once

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "skein/config/config.hpp"
#include "skein/core/formation.hpp"
#include "skein/daemon/control_loop.hpp"

namespace skein::test {

/// n drones (uav1 = leader); formations "tri" (listed) and "column" (generated), "line"
/// (generated); trajectories "hover" at (0, 0, 1) and "circle".
inline std::unique_ptr<config::Config> make_config(int n = 3) {
  auto c = std::make_unique<config::Config>();
  for (int i = 0; i < n; ++i) {
    config::DroneConfig d;
    d.name = "uav" + std::to_string(i + 1);
    d.ip = "127.0.0." + std::to_string(11 + i);
    d.body_id = i + 1;
    d.body_name = d.name;
    c->drones.push_back(d);
  }
  c->leader = "uav1";
  c->control.xy.kp = 60;
  c->control.xy.ki = 2;
  c->control.xy.kd = 20;
  c->control.z.kp = 80;
  c->control.yaw.kp = 60;
  c->control.form_up_s = 4.0;
  c->control.transition_s = 3.0;
  c->safety.geofence_min = core::Vec3(-20, -20, 0);
  c->safety.geofence_max = core::Vec3(20, 20, 3);
  config::FormationSpec tri;
  tri.name = "tri";
  const auto v = core::make_triangle(n - 1, 1.0);
  for (int i = 1; i < n; ++i) tri.drones.push_back("uav" + std::to_string(i + 1));
  tri.slots = v.slots;
  c->formations.push_back(tri);
  config::FormationSpec col;
  col.name = "column";
  col.shape = config::FormationShape::column;
  col.spacing = 1.0;
  c->formations.push_back(col);
  config::FormationSpec line;
  line.name = "line";
  line.shape = config::FormationShape::line;
  line.spacing = 1.0;
  c->formations.push_back(line);
  core::TrajectorySpec hover;
  hover.name = "hover";
  hover.kind = core::TrajectoryKind::hover;
  hover.center = core::Vec3(0, 0, 1.0);
  c->trajectories.push_back(hover);
  core::TrajectorySpec circle;
  circle.name = "circle";
  circle.kind = core::TrajectoryKind::circle;
  circle.center = core::Vec3(0, 0, 1.0);
  circle.radius = 1.0;
  circle.speed = 0.3;
  c->trajectories.push_back(circle);
  c->default_formation = "tri";
  c->default_trajectory = "hover";
  return c;
}

struct FakeDrone {
  core::Vec3 p = core::Vec3::Zero();
  double yaw = 0.0;
  core::FlightStatus flight = core::FlightStatus::landed;
  std::uint32_t seen_seq = 0;
  double busy_until = 0.0;
};

class FakeLab {
 public:
  static constexpr double kDt = 0.02;
  /// `sink`: where a finished identification flight's record goes (ControlStep's `ident`).
  explicit FakeLab(int n = 3, std::unique_ptr<config::Config> cfg = nullptr,
                   daemon::IdentSink* sink = nullptr)
      : step_(cfg ? std::move(cfg) : make_config(n), planner_, sink),
        out_(step_.make_outputs()),
        drones_(static_cast<std::size_t>(n)),
        snap_(static_cast<std::size_t>(n)) {
    // on the ground in a row along y, 1 m apart, behind the origin
    for (int i = 0; i < n; ++i)
      drones_[static_cast<std::size_t>(i)].p = core::Vec3(-1.0 * (i % 2), 1.0 * i - n / 2.0, 0);
    // No mocap source here: the bodies are bound (a default binding is `waiting`, not bound).
    for (auto& s : snap_) s.binding.state = core::BindState::bound_by_name;
  }

  /// One tick: physics for kDt with the previous rc, then the step.
  void tick(std::vector<daemon::OpRequest> ops = {}) {
    t_ += kDt;
    for (std::size_t i = 0; i < drones_.size(); ++i) physics(i);
    for (std::size_t i = 0; i < drones_.size(); ++i) {
      auto& s = snap_[i];
      const auto& d = drones_[i];
      s.pose.x = d.p.x();
      s.pose.y = d.p.y();
      s.pose.z = d.p.z();
      const core::Quat q = core::quat_from_yaw(d.yaw);
      s.pose.qx = q.x();
      s.pose.qy = q.y();
      s.pose.qz = q.z();
      s.pose.qw = q.w();
      s.pose.capture_ns = static_cast<std::int64_t>(t_ * 1e9);
      s.pose.receive_ns = s.pose.capture_ns;
      s.pose.valid = true;
      s.link = core::LinkState::ok;
      s.flight = d.flight;
      s.battery = 80;
    }
    daemon::Snapshot s;
    s.now_ns = static_cast<std::int64_t>(t_ * 1e9);
    s.drones = snap_;
    s.requests = ops;
    if (fresh_reference) reference.receive_ns = s.now_ns;
    s.reference = &reference;
    s.path = path;
    s.remote_leader = remote_leader;
    s.followers = followers;
    if (chunk > 0) {  // the pipelined loop: control_fleet(), then the drones chunk by chunk
      step_.control_fleet(s, t_, out_);
      for (std::size_t b = 0, c = chunk; b < drones_.size(); b += c, c *= chunk_growth)
        step_.control_drones(b, b + c, out_);  // the last range runs past size(): clamped
      after_control = out_;
      step_.record(s, out_);
    } else if (split || control_only) {  // the loop's order: control(), rc out, then record()
      step_.control(s, t_, out_);
      after_control = out_;
      if (!control_only) step_.record(s, out_);
    } else {
      step_.step(s, t_, out_);
    }
    for (std::size_t k = 0; k < out_.n_replies; ++k) replies.push_back(out_.replies[k]);
  }
  void run(double seconds) {
    const int n = static_cast<int>(seconds / kDt + 0.5);
    for (int k = 0; k < n; ++k) tick();
  }
  /// Sends one request and returns its reply (running ticks until it arrives, up to 1 s).
  daemon::OpReply request(daemon::OpKind kind, const char* arg = "", const char* arg2 = "",
                          const config::Config* cfg = nullptr) {
    daemon::OpRequest r;
    r.id = ++next_id_;
    r.kind = kind;
    daemon::set_field(r.arg, arg);
    daemon::set_field(r.arg2, arg2);
    r.new_config = cfg;
    replies.clear();
    tick({r});
    for (int k = 0; k < 50; ++k) {
      for (const auto& rep : replies)
        if (rep.id == r.id) return rep;
      tick();
    }
    return daemon::OpReply{};
  }

  daemon::ControlStep& step() { return step_; }
  const daemon::Outputs& out() const { return out_; }
  /// Drone i's next snapshot: its binding stays as set (tick() rewrites pose, link and flight).
  daemon::DroneSnapshot& snapshot(std::size_t i) { return snap_[i]; }
  FakeDrone& drone(std::size_t i) { return drones_[i]; }
  double t() const { return t_; }
  std::vector<daemon::OpReply> replies;
  /// The external leader reference the loop sees (trajectory "external"); with
  /// `fresh_reference` it is re-stamped every tick, as a publisher at the loop rate would.
  core::ReferenceSample reference;
  bool fresh_reference = false;
  /// The external leader reference's Path the loop sees (null: none; core/reference_path.hpp).
  const core::ReferencePath* path = nullptr;
  /// The remote leader's share the loop sees (dds.remote_leader; null: none).
  const core::RemoteLeaderSample* remote_leader = nullptr;
  /// Ticks run ControlStep::control() then record() (as ControlLoop does) instead of step();
  /// control_only: control() alone.
  bool split = false;
  bool control_only = false;
  /// > 0: ticks run control_fleet(), control_drones() over `chunk` drones, then chunk x
  /// chunk_growth, ... (ControlLoop with loop.rc_chunk: growth 2), then record().
  std::size_t chunk = 0;
  std::size_t chunk_growth = 1;
  /// With split or control_only: the outputs as control() left them, before record().
  daemon::Outputs after_control;
  /// The follower daemons' states the loop sees (dds.follower_daemons; empty: none).
  std::span<const core::FollowerSample> followers;

  /// Where drone i's slot is in the world now (leader pose + R(psi_L) l^d).
  core::Vec3 slot_world(std::size_t i) {
    const auto& L = drones_[0];
    const core::Slot& s = step_.slot(i);
    return L.p + core::Vec3(std::cos(L.yaw) * s.lx - std::sin(L.yaw) * s.ly,
                            std::sin(L.yaw) * s.lx + std::cos(L.yaw) * s.ly, s.dz);
  }

 private:
  void physics(std::size_t i) {
    auto& d = drones_[i];
    const auto& a = out_.actions.empty() ? daemon::ActionOut{} : out_.actions[i];
    if (a.seq != d.seen_seq) {
      d.seen_seq = a.seq;
      if (a.action == core::Action::takeoff && d.flight == core::FlightStatus::landed) {
        d.flight = core::FlightStatus::taking_off;
        d.busy_until = t_ + 1.0;
      } else if (a.action == core::Action::land && d.flight != core::FlightStatus::landed) {
        d.flight = core::FlightStatus::landing;
        d.busy_until = t_ + 1.0;
      } else if (a.action == core::Action::emergency) {
        d.flight = core::FlightStatus::landed;
        d.p.z() = 0;
      }
    }
    if (d.flight == core::FlightStatus::taking_off) {
      d.p.z() = std::min(0.8, d.p.z() + 0.8 * kDt);
      if (t_ >= d.busy_until) d.flight = core::FlightStatus::flying;
      return;
    }
    if (d.flight == core::FlightStatus::landing) {
      d.p.z() = std::max(0.0, d.p.z() - 1.0 * kDt);
      if (t_ >= d.busy_until) {
        d.flight = core::FlightStatus::landed;
        d.p.z() = 0;
      }
      return;
    }
    if (d.flight != core::FlightStatus::flying || out_.rc.empty()) return;
    const auto& rc = out_.rc[i];
    if (!rc.stream) return;
    const double fwd = rc.b / 100.0, right = rc.a / 100.0;  // 1 m/s at full stick
    d.p.x() += (std::cos(d.yaw) * fwd + std::sin(d.yaw) * right) * kDt;
    d.p.y() += (std::sin(d.yaw) * fwd - std::cos(d.yaw) * right) * kDt;
    d.p.z() += rc.c / 100.0 * kDt;
    d.yaw = core::wrap_angle(d.yaw - rc.d / 100.0 * 1.5 * kDt);
  }

  daemon::InlinePlanner planner_;
  daemon::ControlStep step_;
  daemon::Outputs out_;
  std::vector<FakeDrone> drones_;
  std::vector<daemon::DroneSnapshot> snap_;
  double t_ = 100.0;
  std::uint64_t next_id_ = 0;
};

/// Daemon A's leader (drone 0 of `a`) as A's bridge fills the leader share from A's views
/// (core/remote_leader.hpp): its pose, its supervisor's velocity, A's fleet state, its flight
/// status and whether it is tracked. The caller sets the formation, the times and seq.
inline void share_leader(FakeLab& a, core::RemoteLeaderSample& share) {
  const auto& L = a.step().supervisor().drone(0);
  const auto& d = a.drone(0);
  share.position[0] = d.p.x();
  share.position[1] = d.p.y();
  share.position[2] = d.p.z();
  share.yaw = d.yaw;
  for (int k = 0; k < 3; ++k) share.velocity[k] = L.velocity[k];
  share.fleet = a.step().supervisor().state();
  share.flight = d.flight;
  share.leader_tracked = L.pose_ok;
}

}  // namespace skein::test
