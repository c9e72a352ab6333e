// The per-tick step: the orchestrator of the flight path's rooms (see control_step.hpp).
#include "skein/daemon/control_step.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>

#include "skein/core/frames.hpp"
#include "skein/core/join_clearance.hpp"
#include "skein/core/setpoint.hpp"
#include "skein/daemon/loop_config.hpp"
#include "skein/daemon/operator_commands.hpp"

namespace skein::daemon {

using core::DroneMode;
using core::FleetState;

namespace {
bool remote(const config::Config& c) noexcept {
  return !c.dds.remote_leader.empty();
}
// The supervisor's drones: the config's, then a remote leader (flown by another daemon).
std::vector<std::string> names_of(const config::Config& c) {
  std::vector<std::string> v;
  for (const auto& d : c.drones) v.push_back(d.name);
  if (remote(c)) v.push_back(c.leader);
  return v;
}
std::size_t leader_of(const config::Config& c) {
  if (remote(c)) return c.drones.size();
  const int i = c.drone_index(c.leader);
  if (i < 0) throw std::invalid_argument("leader '" + c.leader + "' is not a drone");
  return static_cast<std::size_t>(i);
}
// The modes an identification flies in (ident_flight.hpp): the law holds the drone under test.
bool under_law(DroneMode m) noexcept {
  return m == DroneMode::track || m == DroneMode::form || m == DroneMode::hold;
}
}  // namespace

ControlStep::ControlStep(std::unique_ptr<config::Config> cfg, Planner& planner, IdentSink* ident)
    : planner_(planner),
      n_(cfg ? cfg->drones.size() : 0),
      leader_(cfg ? leader_of(*cfg) : 0),
      sup_(cfg ? supervisor_params(*cfg) : core::SupervisorParams{},
           cfg ? names_of(*cfg) : std::vector<std::string>{}, leader_),
      ident_sink_(ident),
      fs_(n_) {
  if (!cfg) throw std::invalid_argument("ControlStep: no config");
  if (n_ == 0 || n_ > kMaxDrones)
    throw std::invalid_argument("ControlStep: drone count must be 1.." +
                                std::to_string(kMaxDrones));
  if (cfg->formations.size() > kMaxFormations)
    throw std::invalid_argument("ControlStep: at most " + std::to_string(kMaxFormations) +
                                " formations");
  resolve_generated_formations(*cfg);
  remote_ = remote(*cfg);
  cross_ = !remote_ && !cfg->dds.follower_daemons.empty();
  if (cfg->dds.follower_daemons.size() > core::kMaxFollowerDaemons)
    throw std::invalid_argument("ControlStep: at most " +
                                std::to_string(core::kMaxFollowerDaemons) + " follower daemons");
  for (const auto& d : cfg->drones) own_names_.push_back(d.name);
  active_ = std::make_unique<bool[]>(n_);
  cfg_ = std::move(cfg);
  gains_.assign(n_, core::LawGains{});
  history_.assign(n_, core::CommandHistory{});
  load_gains(*cfg_);
  table_.assign(kMaxFormations * n_, core::Slot{});
  cur_slot_.assign(n_, core::Slot{});
  law_.assign(n_, core::LawState{});
  prev_mode_.assign(n_, DroneMode::off);
  inputs_.assign(n_ + (remote_ ? 1 : 0), core::DroneInput{});
  law_out_.assign(n_, LawTick{});
  char why[160];
  if (!check_formations(*cfg_, why, sizeof why)) throw std::invalid_argument(why);
  load_table(*cfg_);
  formation_ = std::max(0, find_formation(*cfg_, ""));
  trajectory_ = std::max(0, find_trajectory(*cfg_, ""));
  if (!cfg_->formations.empty()) command_slots();
}

ControlStep::~ControlStep() = default;

Outputs ControlStep::make_outputs() const {
  Outputs o;
  o.rc.assign(n_, tello::RcCommand{});
  o.actions.assign(n_, ActionOut{});
  o.views.assign(n_, DroneView{});
  o.replies.assign(kMaxOpsPerTick + 4, OpReply{});
  // Per drone: its tick record and, once a second, its "link" quality event; and every event the
  // supervisor can report in one step (the whole fleet changes mode at a start).
  o.logs.assign(2 * n_ + core::Supervisor::event_capacity(n_ + 1) + 2 * kMaxOpsPerTick + 8,
                LogRecord{});
  return o;
}

// The slot table of a config that passed check_formations().
void ControlStep::load_table(const config::Config& c) noexcept {
  std::fill(table_.begin(), table_.end(), core::Slot{});
  for (std::size_t f = 0; f < c.formations.size(); ++f) {
    const auto& spec = c.formations[f];
    for (std::size_t k = 0; k < spec.drones.size(); ++k) {
      const int i = c.drone_index(spec.drones[k]);  // < 0: a follower daemon's drone
      if (i >= 0) table_[f * n_ + static_cast<std::size_t>(i)] = spec.slots[k];
    }
  }
}

void ControlStep::load_gains(const config::Config& c) noexcept {
  for (std::size_t i = 0; i < n_ && i < c.drones.size(); ++i)
    gains_[i] = law_gains(c.control, c.drones[i].model);
}

// Drone j's state at t_to: with control.predictor, predicted from its last accepted pose and
// the rc already sent (core/predictor.hpp); without, the measured state. Control-loop safe.
core::KinematicState ControlStep::state_at(std::size_t j, double t, double t_to) const noexcept {
  if (j >= n_) return core::remote_leader_state(remote_sample_, t_to);  // the remote leader
  const auto& st = sup_.drone(j);
  core::KinematicState x;
  x.position = st.position;
  x.velocity = st.velocity;
  x.yaw = st.yaw;
  if (!cfg_->control.predictor || !st.tracked) return x;
  return core::predict(gains_[j].model, history_[j], x, t - st.mocap_age_s, t_to);
}

// How far ahead drone i's law looks: its delay with the predictor, else 0.
double ControlStep::horizon(std::size_t i) const noexcept {
  return cfg_->control.predictor ? gains_[i].model.x.delay_s : 0.0;
}

// The position of the closest other tracked, airborne drone to drone i (null: none).
// Control-loop safe (O(drones)).
const core::Vec3* ControlStep::nearest_other(std::size_t i) const noexcept {
  const core::Vec3* best = nullptr;
  double d2 = 0.0;
  for (std::size_t j = 0; j < n_; ++j) {
    const auto& o = sup_.drone(j);
    if (j == i || !o.tracked || !o.airborne) continue;
    const double e = (o.position - sup_.drone(i).position).squaredNorm();
    if (best == nullptr || e < d2) {
      best = &o.position;
      d2 = e;
    }
  }
  return best;
}

// The leader's reference acceleration when it flies a trajectory (the followers' feed-forward:
// its measured acceleration would be the second difference of mocap noise). Control-loop safe.
core::Vec3 ControlStep::leader_acceleration(double ahead_s) const noexcept {
  if (remote_) {  // the leader's daemon sends its trajectory's acceleration (0 off-track)
    const auto& a = remote_sample_.acceleration;
    return core::Vec3(a[0], a[1], a[2]);
  }
  if (sup_.drone(leader_).mode != DroneMode::track || leader_waits() || trajectory_ < 0 ||
      static_cast<std::size_t>(trajectory_) >= cfg_->trajectories.size())
    return core::Vec3::Zero();
  return core::sample(cfg_->trajectories[static_cast<std::size_t>(trajectory_)],
                      sup_.trajectory_time() + ahead_s)
      .acceleration;
}

// The rc just sent to drone i, in the law's axes, for the predictor. Control-loop safe.
void ControlStep::remember(std::size_t i, double t, const tello::RcCommand& rc) noexcept {
  if (!rc.stream) {
    history_[i].clear();  // not flying under the law: nothing of ours is in flight
    return;
  }
  history_[i].push(t, core::law_inputs(rc));
}

void ControlStep::command_slots() noexcept {
  for (std::size_t i = 0; i < n_; ++i)
    cur_slot_[i] = table_[static_cast<std::size_t>(formation_) * n_ + i];
}

PlanLimits ControlStep::plan_limits() const noexcept {
  PlanLimits l;
  l.duration_s = cfg_->control.transition_s;
  l.max_speed_mps = cfg_->control.transition_max_speed_mps;
  l.min_separation_m = cfg_->safety.min_separation_m;
  return l;
}

void ControlStep::event(Outputs& out, int drone, const char* kind, const char* text) noexcept {
  push_event(out, now_ns_, tick_, sup_.state(), drone, kind, text);
}

void ControlStep::reply(Outputs& out, std::uint64_t id, bool ok, const char* text,
                        const config::Config* release) noexcept {
  char buf[160];
  std::snprintf(buf, sizeof buf, "%s %s", ok ? "accepted:" : "refused:", text);
  event(out, -1, "command", buf);
  if (out.n_replies >= out.replies.size()) return;  // cannot happen: sized for kMaxOpsPerTick
  OpReply& r = out.replies[out.n_replies++];
  r = OpReply{};
  r.id = id;
  r.accepted = ok;
  set_field(r.reason, text);
  r.release = release;
}

void ControlStep::handle(const OpRequest& r, double t, Outputs& out) noexcept {
  if (r.kind == OpKind::reload) return handle_reload(r, out);
  if (r.kind == OpKind::identify) return handle_identify(r, t, out);
  if (remote_ && r.kind == OpKind::start) {
    char why[160];
    std::snprintf(why, sizeof why,
                  "%.40s is flown by another daemon: these drones take off when it does",
                  cfg_->leader.c_str());
    return reply(out, r.id, false, why);
  }
  if (remote_ && r.kind == OpKind::formation) {
    char why[160];
    std::snprintf(why, sizeof why,
                  "%.40s is flown by another daemon, the authority for formation switches: send "
                  "it to daemon %.31s",
                  cfg_->leader.c_str(),
                  remote_sample_.source[0] != '\0' ? remote_sample_.source : "(none heard yet)");
    return reply(out, r.id, false, why);
  }
  const Resolved q = resolve(r, *cfg_);
  if (!q.ok) return reply(out, r.id, false, q.text);
  if (r.kind == OpKind::formation) return request_switch(r, q.formation, t, out);
  char why[160] = {};
  if (!sup_.check(q.cmd, why)) return reply(out, r.id, false, why);
  sup_.apply(q.cmd, t);
  reply(out, r.id, true, q.text);
  if (r.kind == OpKind::start) {
    trajectory_ = q.trajectory;
    begin_flight(q.formation);
  } else if (r.kind == OpKind::trajectory) {
    trajectory_ = q.trajectory;
  }
  if (trajectory_ == kExternalTrajectory) ref_since_ = t;  // a fresh reference from now
}

// An operator `formation`: checked here, planned off the loop, replied when the plan is back.
// Across daemons (cross_): every listed follower daemon's state must be fresh and known; their
// active drones join the one assignment (core/cross_switch.hpp).
void ControlStep::request_switch(const OpRequest& r, int f, double t, Outputs& out) noexcept {
  char why[160] = {};
  if (xf_ == CrossFormup::held) {  // its followers hold where they took off: no plan from there
    std::snprintf(why, sizeof why, "the form-up is held (%.104s): no switch in this flight",
                  alert_);
    return reply(out, r.id, false, why);
  }
  if (const char* no = fs_.switch_refusal()) return reply(out, r.id, false, no);
  if (f == formation_ && !fs_.switch_flying()) {
    std::snprintf(why, sizeof why, "already in formation %s", r.arg);
    return reply(out, r.id, false, why);
  }
  core::Command c;
  c.kind = core::CommandKind::formation;
  if (!sup_.check(c, why)) return reply(out, r.id, false, why);
  const auto& spec = cfg_->formations[static_cast<std::size_t>(f)];
  std::span<const core::FollowerSample> remote;
  if (cross_) {
    const auto& ids = cfg_->dds.follower_daemons;
    if (!core::check_followers(std::span(followers_.data(), n_followers_), ids, t,
                               core::kFollowerTimeout_s, why, sizeof why))
      return reply(out, r.id, false, why);
    remote = std::span(followers_.data(), ids.size());
  }
  if (!fs_.request_switch(r.id, f, spec.slots, sup_, leader_, cur_slot_, formation_, plan_limits(),
                          planner_, remote, why, sizeof why))
    reply(out, r.id, false, why);
}

void ControlStep::handle_reload(const OpRequest& r, Outputs& out) noexcept {
  const config::Config* nc = r.new_config;
  if (!nc) return reply(out, r.id, false, "reload: no config");
  if (ident_.flying() || ident_.fitting())
    return reply(out, r.id, false, "an identification is running: reload after it", nc);
  char why[160] = {};
  const ReloadCheck c = check_reload(*cfg_, *nc, fs_.blocks_reload(), sup_.state(), formation_,
                                     trajectory_, why, sizeof why);
  if (c.refusal) return reply(out, r.id, false, c.refusal, nc);
  load_table(*nc);
  load_gains(*nc);
  sup_.set_params(supervisor_params(*nc));
  formation_ = c.formation >= 0 ? c.formation : std::max(0, find_formation(*nc, ""));
  trajectory_ = c.trajectory != -1 ? c.trajectory : std::max(0, find_trajectory(*nc, ""));
  if (!c.running && !nc->formations.empty()) command_slots();
  const config::Config* old = cfg_.release();
  cfg_.reset(nc);
  reply(out, r.id, true, "reloaded: gains, formations, trajectories and limits swapped", old);
}

// `identify [drones] [axes]`: an identification flight (core/ident_plan.hpp) while the fleet
// flies or holds (not during a switch); the reply comes at once, the fit later (IdentWorker).
void ControlStep::handle_identify(const OpRequest& r, double t, Outputs& out) noexcept {
  const FleetState s = sup_.state();
  if (s != FleetState::flying && s != FleetState::holding)
    return reply(out, r.id, false, "identify: the fleet must be flying or holding (start first)");
  const IdentRequest q = resolve_identify(r, *cfg_);
  if (!q.ok) return reply(out, r.id, false, q.text);
  char bad[120] = {};
  for (std::size_t i = 0; i < n_; ++i)
    if ((q.drones & (1u << i)) != 0 && !under_law(sup_.drone(i).mode)) {
      std::snprintf(bad, sizeof bad, "identify: %s is not under the law (mode %s)",
                    cfg_->drones[i].name.c_str(), core::to_string(sup_.drone(i).mode));
      return reply(out, r.id, false, bad);
    }
  const core::IdentPlan plan = core::make_ident_plan(q.drones, q.axes);
  const char* why = "";
  if (!ident_.begin(plan, t, &why)) return reply(out, r.id, false, why);
  char msg[120];
  std::snprintf(msg, sizeof msg, "identifying: %zu segments, %.0f s; then the fit", plan.count,
                plan.duration_s());
  reply(out, r.id, true, msg);
}

// The identification flight's schedule; it stops when the fleet leaves flying/holding, and a
// segment whose drone leaves the law is marked disturbed (its record has a gap: not fitted).
void ControlStep::advance_identify(double t, Outputs& out) noexcept {
  if (!ident_.flying()) return;
  const FleetState s = sup_.state();
  if (s != FleetState::flying && s != FleetState::holding) {
    ident_.abort();
    event(out, -1, "identify", "aborted: the fleet left flying/holding");
    return;
  }
  if (ident_.advance(t, ident_sink_)) return event(out, -1, "identify", "flight done: fitting");
  const std::size_t i = ident_.plan().segments[ident_.segment()].drone;
  if (i < n_ && !under_law(sup_.drone(i).mode) && ident_.disturb()) {
    char text[104];
    std::snprintf(text, sizeof text, "segment %zu: %.40s left the law (mode %s): not fitted",
                  ident_.segment() + 1, cfg_->drones[i].name.c_str(),
                  core::to_string(sup_.drone(i).mode));
    event(out, static_cast<int>(i), "identify", text);
  }
}

void ControlStep::poll_plan(double t, Outputs& out) noexcept {
  switch (fs_.poll(planner_, sup_.state(), t)) {
    case FormationSwitch::Polled::nothing:
      return;
    case FormationSwitch::Polled::formup_started:
      return;
    case FormationSwitch::Polled::formup_ready:
      return formup_planned(t, out);
    case FormationSwitch::Polled::formup_unplanned: {
      char text[104];
      if (xf_ == CrossFormup::planning || xf_ == CrossFormup::fallback) {
        std::snprintf(text, sizeof text, "%s form-up unplanned (%.60s)",
                      xf_ == CrossFormup::planning ? "the joint" : "its own", fs_.result().reason);
        return xf_ == CrossFormup::planning ? formup_fallback(t, out, text)
                                            : formup_held(out, text);
      }
      std::snprintf(text, sizeof text, "form-up unplanned (%.60s): straight to the slots",
                    fs_.result().reason);
      event(out, -1, "formup", text);
      return;
    }
    case FormationSwitch::Polled::switch_infeasible:
      return reply(out, fs_.result().op_id, false, fs_.result().reason);
    case FormationSwitch::Polled::switch_ready:
      break;
  }
  core::Command c;
  c.kind = core::CommandKind::formation;
  c.switch_duration_s = fs_.result().total_duration_s;
  char why[160];
  if (!sup_.check(c, why)) {
    fs_.abandon_switch();
    return reply(out, fs_.result().op_id, false, why);
  }
  if (cross_) {  // shared, then flown when every follower daemon has acked (advance_acks)
    const PlanResult& p = fs_.result();
    fs_.hold();
    ack_op_ = p.op_id;
    core::share_plan(p, std::span(followers_.data(), cfg_->dds.follower_daemons.size()), n_,
                     ++switch_id_,
                     cfg_->formations[static_cast<std::size_t>(p.formation)].name.c_str(), shared_);
    acks_ = core::open_acks(switch_id_,
                            std::span(followers_.data(), cfg_->dds.follower_daemons.size()), t);
    char text[104];
    std::snprintf(text, sizeof text, "switch %u to %.40s planned: waiting for %zu acks",
                  static_cast<unsigned>(switch_id_), shared_.formation, acks_.n);
    event(out, -1, "switch", text);
    return;
  }
  sup_.apply(c, t);
  fs_.begin_switch(t);
  const PlanResult& p = fs_.plan();
  char msg[160];
  std::snprintf(msg, sizeof msg, "switching to %s: %d ms, min separation %d mm",
                cfg_->formations[static_cast<std::size_t>(p.formation)].name.c_str(),
                static_cast<int>(p.total_duration_s * 1000),
                static_cast<int>(p.min_separation_m * 1000));
  reply(out, p.op_id, true, msg);
}

// Drone i's set-point (core/setpoint.hpp), the law that flies it (track_point, or follow():
// eq. 1-9 with the PIDs of eq. 10-12), its rc and action; the law's output is kept for record().
void ControlStep::control_drone(std::size_t i, double t, double dt, Outputs& out) noexcept {
  const auto& st = sup_.drone(i);
  const bool mode_changed = st.mode != prev_mode_[i];
  if (mode_changed) {
    law_[i] = core::LawState{};  // bumpless enough: a fresh PID for every new controlled mode
    prev_mode_[i] = st.mode;
  }
  core::SetpointContext ctx;
  if (trajectory_ >= 0 && static_cast<std::size_t>(trajectory_) < cfg_->trajectories.size())
    ctx.trajectory = &cfg_->trajectories[static_cast<std::size_t>(trajectory_)];
  const double ahead = horizon(i);
  ctx.trajectory_time = sup_.trajectory_time() + ahead;  // the reference when the rc acts
  ctx.min_separation_m = cfg_->safety.min_separation_m;
  if (st.mode == DroneMode::form) ctx.slot = fs_.slot(i, t + ahead, cur_slot_[i]);
  core::Setpoint sp = core::setpoint(st, ctx);
  if (i == leader_ && st.mode == DroneMode::track && leader_waits()) {
    sp.target = core::Target{};  // where it took off, still (advance_leader_hold)
    sp.target.position = lead_at_;
    sp.target.yaw = lead_yaw_;
  }
  if (i == leader_ && trajectory_ == kExternalTrajectory && st.mode == DroneMode::track) {
    if (mode_changed) {  // the reference is flown from where the leader is
      ref_target_ = st.position;
      ref_yaw_ = st.yaw;
    }
    core::ReferenceLimits lim;
    lim.geofence_min = cfg_->safety.geofence_min;
    lim.geofence_max = cfg_->safety.geofence_max;
    lim.max_speed_mps = cfg_->safety.max_speed_mps;
    sp.target = core::reference_target(ref_, ref_target_, ref_yaw_, dt, lim);
    ref_target_ = sp.target.position;
    ref_yaw_ = sp.target.yaw;
  }
  const bool testing = ident_.testing(i) && under_law(st.mode);
  if (testing) {  // identification: hold where the segment began, one axis open-loop
    sp.kind = core::SetpointKind::point;
    sp.target = ident_.target(st, nearest_other(i));
  }

  const core::KinematicState me = state_at(i, t, t + ahead);
  const core::Pose self{me.position, core::quat_from_yaw(me.yaw), me.yaw};
  LawTick law;
  tello::RcCommand rc;
  switch (sp.kind) {
    case core::SetpointKind::point:
      law.out = core::track_point(sp.target, self, gains_[i], law_[i], dt);
      law.law = true;
      break;
    case core::SetpointKind::follow: {
      const core::KinematicState L = state_at(leader_, t, t + ahead);
      const core::Pose leader{L.position, core::quat_from_yaw(L.yaw), L.yaw};
      core::LeaderMotion motion;
      motion.velocity = L.velocity;
      motion.acceleration = leader_acceleration(ahead);
      motion.slot_velocity = fs_.slot_velocity(i, t + ahead);
      law.out = core::follow(leader, &motion, self, sp.slot, gains_[i], law_[i], dt);
      law.law = true;
      break;
    }
    case core::SetpointKind::hover:
      rc.stream = true;
      break;
    case core::SetpointKind::none:
      break;
  }
  if (law.law) {
    law.ahead_s = ahead;
    rc.a = static_cast<std::int8_t>(law.out.rc.a);
    rc.b = static_cast<std::int8_t>(law.out.rc.b);
    rc.c = static_cast<std::int8_t>(law.out.rc.c);
    rc.d = static_cast<std::int8_t>(law.out.rc.d);
    rc.stream = true;
  }
  if (testing && law.law) {
    ident_.override(rc, law_[i]);
    ident_.record(st, t, rc);
  }
  out.rc[i] = rc;
  remember(i, t, rc);
  out.actions[i] = ActionOut{st.action, st.action_seq};
  law_out_[i] = law;
}

void ControlStep::take_inputs(const Snapshot& s, Outputs& out) noexcept {
  for (std::size_t i = 0; i < n_ && i < s.drones.size(); ++i) {
    const DroneSnapshot& d = s.drones[i];
    core::DroneInput& in = inputs_[i];
    in.link = d.link;
    in.flight = d.flight;
    in.battery_pct = d.battery < 0 ? 100.0 : static_cast<double>(d.battery);
    const std::int64_t ts = d.pose.capture_ns != 0 ? d.pose.capture_ns : d.pose.receive_ns;
    in.has_sample = ts != 0;
    in.sample_time_s = static_cast<double>(ts) * 1e-9;
    in.sample_valid = d.pose.valid;
    in.position = core::Vec3(d.pose.x, d.pose.y, d.pose.z);
    in.orientation = core::Quat(d.pose.qw, d.pose.qx, d.pose.qy, d.pose.qz);
    // A changed binding goes to the flight log (events.csv, kind "binding") from here, beside
    // the receiver thread's spdlog line: "uav2 mocap body 'uav2' is not in the server's ...".
    if (!d.binding.same_as(in.binding)) {
      char text[264];
      binding_text(text, sizeof text, cfg_->drones[i].name.c_str(), d.binding);
      event(out, static_cast<int>(i), "binding", text);  // cut to the record's text field
    }
    in.binding = d.binding;
    in.tello = d.tello;
  }
}

// What the status shows of a drone's link from the snapshot (record_drone keeps it). For the
// status only: record() does it, after the rc went out. Control-loop safe.
void ControlStep::take_views(const Snapshot& s, Outputs& out) const noexcept {
  for (std::size_t i = 0; i < n_ && i < s.drones.size(); ++i) {
    const DroneSnapshot& d = s.drones[i];
    out.views[i].battery = d.battery;
    out.views[i].quality = d.quality;
    out.views[i].action = d.action;
    std::memcpy(out.views[i].address, d.address, sizeof d.address);
    std::memcpy(out.views[i].serial, d.serial, sizeof d.serial);
    out.views[i].identity = d.identity;
  }
}

void ControlStep::log_events(const Snapshot& s, double t, Outputs& out) noexcept {
  char text[104];
  // Once a second each drone's link quality goes to the flight log (events.csv, kind "link").
  if (t - last_link_log_ >= 1.0) {
    last_link_log_ = t;
    for (std::size_t i = 0; i < n_ && i < s.drones.size(); ++i) {
      link_text(text, sizeof text, s.drones[i].quality);
      event(out, static_cast<int>(i), "link", text);
    }
  }
  for (const auto& e : sup_.events()) {
    const char* name = drone_name(e.drone);
    const bool alert = e.kind == core::SupervisorEvent::Kind::alert && e.drone >= 0;
    const char* note = alert ? sup_.note(static_cast<std::size_t>(e.drone)) : "";
    if (alert) set_field(alert_, note);  // the status's "alert" until the next start
    supervisor_event_text(text, sizeof text, e, name, note);
    // The remote leader is none of this daemon's drones: its events are the fleet's.
    const bool fleet = e.kind == core::SupervisorEvent::Kind::fleet_state ||
                       static_cast<std::size_t>(e.drone) >= n_;
    event(out, fleet ? -1 : e.drone, supervisor_event_kind(e), text);
  }
}

// A start (the operator's, or following a remote leader's): the formation's slots commanded,
// the law's state and the form-up/switch phase reset, no alert. Control-loop safe.
void ControlStep::begin_flight(int formation) noexcept {
  formation_ = formation;
  command_slots();
  std::fill(law_.begin(), law_.end(), core::LawState{});
  fs_.reset();
  if (xf_ != CrossFormup::none) {  // a form-up across daemons of the last flight: withdrawn
    acks_ = core::AckBook{};
    shared_ = core::SharedSwitch{};
  }
  xf_ = CrossFormup::none;
  formup_mark_ = false;
  lead_hold_ = false;
  formup_wait_ = false;
  alert_[0] = '\0';
}

const char* ControlStep::drone_name(int i) const noexcept {
  if (i < 0) return "";
  const auto k = static_cast<std::size_t>(i);
  return k < n_ ? cfg_->drones[k].name.c_str() : cfg_->leader.c_str();
}

// The remote leader (core/remote_leader.hpp): its share is the supervisor's input for the
// leader (while this fleet is on the ground it counts as landed: a start is checked on this
// daemon's drones, and the takeoff begins with the leader where it is); after the supervisor's
// step, this fleet follows the leader's (start, land). Control-loop safe.
void ControlStep::remote_rules(const Snapshot& s) noexcept {
  if (s.remote_leader != nullptr) remote_sample_ = *s.remote_leader;
  core::DroneInput& in = inputs_[n_];
  in = core::remote_leader_input(remote_sample_);
  const FleetState b = sup_.state();
  if (b == FleetState::idle || b == FleetState::landed) in.flight = core::FlightStatus::landed;
}

void ControlStep::fill_fleet(Outputs& out) const noexcept {
  FleetView& f = out.fleet;
  f.state = static_cast<std::uint8_t>(sup_.state());
  set_field(f.formation, cfg_->formations.empty()
                             ? ""
                             : cfg_->formations[static_cast<std::size_t>(formation_)].name);
  set_field(f.trajectory, trajectory_name(*cfg_, trajectory_));
  f.trajectory_time = sup_.trajectory_time();
  f.formup_left_s = fs_.formup_left(last_t_);
  std::uint64_t rej = 0;
  for (std::size_t i = 0; i < n_; ++i) rej += sup_.drone(i).rejected_poses;
  f.rejected_poses = rej;
  set_field(f.alert, alert_);
  f.identifying = ident_.flying();
  f.ident_segment = static_cast<std::uint16_t>(ident_.segment());
  f.ident_segments = static_cast<std::uint16_t>(ident_.plan().count);
}

// The external reference's age for the supervisor's leader-lost rules. While the fleet is not
// yet flying on it (taking off, forming) its age does not count: the clock starts when flying
// begins (or when it is selected in flight). The reference is the latest PoseStamped or the
// latest Path sampled now, whichever came last (core::choose_reference). Control-loop safe.
void ControlStep::reference_rules(const Snapshot& s, double t) noexcept {
  if (s.reference != nullptr || s.path != nullptr)
    ref_ = core::choose_reference(s.reference != nullptr ? *s.reference : core::ReferenceSample{},
                                  s.path, s.now_ns);
  if (trajectory_ != kExternalTrajectory) return sup_.set_reference_age(-1.0);
  const FleetState st = sup_.state();
  if (st != FleetState::flying && st != FleetState::switching && st != FleetState::holding)
    ref_since_ = t;
  sup_.set_reference_age(core::reference_age(ref_, ref_since_, t));
}

// This fleet follows the remote leader's (core::follow_fleet) while its share is fresh: A takes
// off -> a start here (in A's formation when this config has it); A lands -> a land here. A
// start while A's leader is up already (core::follow_start in_flight: this daemon started late)
// joins in flight: the leader counts as up, this fleet's drones take off where they stand and
// form up on it. A fleet landed for a lost leader does not rejoin that flight on its own
// (core::rejoin_latch). Control-loop safe.
void ControlStep::follow_remote(double t, Outputs& out) noexcept {
  const bool fresh = remote_fresh(t);
  const bool was_latched = no_rejoin_;
  no_rejoin_ =
      core::rejoin_latch(no_rejoin_, remote_sample_.fleet, fresh, sup_.state(), sup_.hold_reason());
  const core::FollowFleet f = core::follow_fleet(remote_sample_.fleet, sup_.state(), fresh);
  if (f == core::FollowFleet::none) return;
  if (f == core::FollowFleet::start && no_rejoin_) {
    if (!was_latched || t - last_follow_refusal_ >= 10.0) {  // every 10 s while it lasts
      last_follow_refusal_ = t;
      event(out, -1, "remote",
            "the remote leader's share is back: no rejoin after a lost leader (until it lands)");
    }
    return;
  }
  const core::FollowStart join =
      core::follow_start(remote_sample_.fleet, remote_sample_.flight, sup_.state(), fresh);
  if (f == core::FollowFleet::start && join == core::FollowStart::none) return;
  core::Command c;
  c.kind = f == core::FollowFleet::start ? core::CommandKind::start : core::CommandKind::land;
  char why[160] = {};
  if (!sup_.check(c, why)) {
    if (t - last_follow_refusal_ >= 1.0) {  // once a second while it lasts
      last_follow_refusal_ = t;
      char text[104];
      std::snprintf(text, sizeof text, "remote leader %s: %.70s",
                    core::to_string(remote_sample_.fleet), why);
      event(out, -1, "remote", text);
    }
    return;
  }
  sup_.apply(c, t);
  char text[104];
  if (c.kind == core::CommandKind::start) {
    const bool in_flight = join == core::FollowStart::in_flight && sup_.leader_already_up(t);
    const int f_idx = find_formation(*cfg_, remote_sample_.formation);
    begin_flight(f_idx >= 0 ? f_idx : std::max(0, find_formation(*cfg_, "")));
    std::snprintf(text, sizeof text, "the remote leader %.40s %s: start (formation %.40s)",
                  cfg_->leader.c_str(), in_flight ? "is up: joining in flight" : "took off",
                  cfg_->formations.empty()
                      ? ""
                      : cfg_->formations[static_cast<std::size_t>(formation_)].name.c_str());
  } else {
    std::snprintf(text, sizeof text, "the remote leader's fleet is %s: land",
                  core::to_string(remote_sample_.fleet));
  }
  event(out, -1, "remote", text);
}

// The leader's daemon's fallback form-up (no joint one: core/cross_switch.hpp), its own
// followers' plan checked against the follower daemons' followers (their reported positions and
// commanded slots, fixed points): true when every path clears them by the min separation; else
// the conflict is reported (an event "formup", the status alert) and false: its followers hold.
// Control-loop safe.
bool ControlStep::check_formup(double t, Outputs& out) noexcept {
  const PlanResult& p = fs_.result();
  if (p.conflict_path < 0 || p.conflict_point < 0) return true;
  const char* drone = "?";
  const char* daemon = "?";
  bool position = true;
  core::fixed_point_of(std::span(followers_.data(), n_followers_), t,
                       static_cast<std::size_t>(p.conflict_point), &drone, &daemon, &position);
  const int own = p.drone[static_cast<std::size_t>(p.conflict_path)];
  // The clearance in cm, bounded: a %.2f of any double could not be bounded in the buffer.
  const long cm = std::lround(std::clamp(p.fixed_clearance_m, 0.0, 999.0) * 100.0);
  char text[192];
  std::snprintf(text, sizeof text,
                "form-up conflict: %.20s passes %ld.%02ld m from %.20s's %.20s (%s): holding",
                drone_name(own), cm / 100, cm % 100, daemon, drone,
                position ? "where it is" : "its slot");
  event(out, own, "formup", text);
  set_field(alert_, text);
  return false;
}

// The leader's daemon: a held switch starts when every follower daemon acked it (kSwitchLead_s
// ahead, so that the go reaches them first: at the go tick every needed daemon's latest fresh
// state still acks it, core::take_acks), or is refused (no ack within kAckTimeout_s, a daemon
// dropped it after its ack, the fleet left flying). Follower daemons without an active drone are
// not asked (core::open_acks). A switch flown or refused is withdrawn from the share. Control-loop
// safe.
void ControlStep::advance_acks(double t, Outputs& out) noexcept {
  if (shared_.go && !fs_.switch_flying() && fs_.phase() != FormationSwitch::Phase::formup_flying)
    shared_ = core::SharedSwitch{};  // flown: withdrawn
  if (acks_.id == 0) return;
  if (xf_ == CrossFormup::acking) return advance_formup_acks(t, out);
  if (fs_.phase() != FormationSwitch::Phase::switch_held)
    return withdraw_switch(out, 0, nullptr);  // a new mission reset the phase
  if (sup_.state() != FleetState::flying)
    return withdraw_switch(out, ack_op_,
                           "the fleet left flying before every follower daemon acked");
  std::size_t missing = 0;
  const core::AckVerdict v = core::take_acks(acks_, std::span(followers_.data(), n_followers_), t,
                                             core::kAckTimeout_s, &missing);
  if (v == core::AckVerdict::waiting) return;
  if (v == core::AckVerdict::timed_out || v == core::AckVerdict::dropped) {
    char why[160];
    const auto& ids = cfg_->dds.follower_daemons;
    core::ack_refusal(why, sizeof why, missing < ids.size() ? ids[missing].c_str() : "?", acks_.id,
                      core::kAckTimeout_s, v == core::AckVerdict::dropped);
    return withdraw_switch(out, ack_op_, why);
  }
  const PlanResult& p = fs_.result();
  core::Command c;
  c.kind = core::CommandKind::formation;
  c.switch_duration_s = p.total_duration_s + core::kSwitchLead_s;
  char why[160];
  if (!sup_.check(c, why)) return withdraw_switch(out, ack_op_, why);
  sup_.apply(c, t);
  shared_.go = true;
  shared_.start_s = t + core::kSwitchLead_s;
  acks_ = core::AckBook{};
  fs_.begin_switch(shared_.start_s);
  const PlanResult& f = fs_.plan();
  char msg[160];
  std::snprintf(msg, sizeof msg, "switching to %s across %zu daemons: %d ms, min separation %d mm",
                cfg_->formations[static_cast<std::size_t>(f.formation)].name.c_str(),
                cfg_->dds.follower_daemons.size() + 1, static_cast<int>(f.total_duration_s * 1000),
                static_cast<int>(f.min_separation_m * 1000));
  reply(out, ack_op_, true, msg);
}

// The held switch dropped (nobody moves), the operator's request refused (`op` 0: no reply).
// Control-loop safe.
void ControlStep::withdraw_switch(Outputs& out, std::uint64_t op, const char* why) noexcept {
  if (fs_.phase() == FormationSwitch::Phase::switch_held) fs_.abandon_switch();
  acks_ = core::AckBook{};
  shared_ = core::SharedSwitch{};
  if (op != 0) reply(out, op, false, why);
}

// The remote leader's share is not stale (leader_hold_timeout_s). Control-loop safe.
bool ControlStep::remote_fresh(double t) const noexcept {
  return remote_sample_.receive_ns > 0 &&
         t - core::remote_sample_time(remote_sample_) <= cfg_->safety.leader_hold_timeout_s;
}

// A follower daemon: the leader daemon's shared switch. A new one, while this fleet flies and
// no switch of its own is on, is checked (core::check_shared_switch), held and acked; its go
// starts it at its start time (on this daemon's clock: core::shared_start_time); withdrawn (or
// the share stale) before the go, it is dropped; a go whose start is more than
// core::kMaxGoLate_s in the past (flown, the drones would jump along their paths) or whose start
// offset is outside [kMinStartOffset_s, kMaxStartOffset_s] is dropped too, with an event. A
// switch id refused, dropped or flown is not held again, unless the share's seq went backwards
// (A restarted: its ids start from 1 again). While this daemon's own form-up flies no switch is
// held (an event says so once per id; the follower state's formup_left_s tells A, which refuses
// it at once: core::check_followers). Control-loop safe.
void ControlStep::follow_switch(double t, Outputs& out) noexcept {
  const core::SharedSwitch& sw = remote_sample_.sw;
  const bool fresh = remote_fresh(t);
  char text[104];
  // The share's seq went backwards: A restarted and numbers its switches from 1 again.
  if (remote_sample_.seq < share_seq_) done_id_ = 0;
  share_seq_ = remote_sample_.seq;
  const FleetState st = sup_.state();
  if (fresh && sw.formup && (st == FleetState::taking_off || st == FleetState::forming))
    formup_mark_ = true;  // the leader's daemon plans this flight's form-up
  if (fs_.phase() == FormationSwitch::Phase::formup_held) return follow_formup(t, out);
  if (held_id_ != 0 && fs_.phase() == FormationSwitch::Phase::switch_held) {
    if (!fresh || sw.id != held_id_ || sup_.state() != FleetState::flying) {
      fs_.abandon_switch();
      std::snprintf(text, sizeof text, "switch %u dropped: %s", static_cast<unsigned>(held_id_),
                    !fresh              ? "the share is stale"
                    : sw.id != held_id_ ? "withdrawn by the leader's daemon"
                                        : "the fleet left flying");
      event(out, -1, "switch", text);
      done_id_ = held_id_;
      held_id_ = 0;
    } else if (sw.go) {
      const double start = core::shared_start_time(remote_sample_);
      const double off = sw.start_offset_s;
      // Flown now, a start in the past would make B jump along its paths.
      if (start < t - core::kMaxGoLate_s || off < core::kMinStartOffset_s ||
          off > core::kMaxStartOffset_s) {
        fs_.abandon_switch();
        if (start < t - core::kMaxGoLate_s)
          std::snprintf(text, sizeof text, "switch %u dropped: its go came %.2f s after its start",
                        static_cast<unsigned>(held_id_), t - start);
        else
          std::snprintf(text, sizeof text,
                        "switch %u dropped: start offset %.2f s outside [%.1f, %.1f] s",
                        static_cast<unsigned>(held_id_), off, core::kMinStartOffset_s,
                        core::kMaxStartOffset_s);
        event(out, -1, "switch", text);
        done_id_ = held_id_;
        held_id_ = 0;
        return;
      }
      core::Command c;
      c.kind = core::CommandKind::formation;
      c.switch_duration_s = fs_.result().total_duration_s + std::max(0.0, start - t);
      char why[160];
      if (!sup_.check(c, why)) {
        fs_.abandon_switch();
        std::snprintf(text, sizeof text, "switch %u not flown: %.70s",
                      static_cast<unsigned>(held_id_), why);
        event(out, -1, "switch", text);
        done_id_ = held_id_;
        held_id_ = 0;
        return;
      }
      sup_.apply(c, t);
      fs_.begin_switch(start);
      std::snprintf(text, sizeof text, "switch %u to %.40s: flown with the leader's daemon",
                    static_cast<unsigned>(held_id_), sw.formation);
      event(out, -1, "switch", text);
    }
    return;
  }
  if (held_id_ != 0 && !fs_.switch_flying() &&
      fs_.phase() != FormationSwitch::Phase::formup_flying) {  // flown (or reset): not again
    done_id_ = held_id_;
    held_id_ = 0;
  }
  if (held_id_ != 0 || !fresh || sw.id == 0 || sw.id == done_id_ || sw.formup) return;
  if (fs_.phase() != FormationSwitch::Phase::idle || sup_.state() != FleetState::flying) {
    const double left = fs_.formup_left(t);
    if (left > 0 && waited_id_ != sw.id) {  // said once: A refuses it (the state carries it)
      waited_id_ = sw.id;
      const long ds = std::lround(std::min(left, core::kMaxFormupLeft_s) * 10.0);  // bounded
      std::snprintf(text, sizeof text,
                    "switch %u not held: this daemon's form-up flies %ld.%ld s more",
                    static_cast<unsigned>(sw.id), ds / 10, ds % 10);
      event(out, -1, "switch", text);
    }
    return;
  }
  for (std::size_t i = 0; i < n_; ++i) active_[i] = follower_active(i);
  char why[160];
  if (!core::check_shared_switch(sw, own_names_, std::span<const bool>(active_.get(), n_), why,
                                 sizeof why)) {
    done_id_ = sw.id;
    std::snprintf(text, sizeof text, "switch refused: %.80s", why);
    event(out, -1, "switch", text);
    return;
  }
  PlanResult& p = fs_.hold_buffer();
  core::plan_from_shared(sw, own_names_, p);
  p.formation = find_formation(*cfg_, sw.formation);
  fs_.hold();
  held_id_ = sw.id;
  std::snprintf(text, sizeof text, "switch %u to %.40s held: acknowledged (%zu drones here)",
                static_cast<unsigned>(held_id_), sw.formation, p.n);
  event(out, -1, "switch", text);
}

// A follower daemon's drone i takes part in a switch: airborne, tracked, not retired, and the
// remote leader tracked (its leader-frame position means something). Control-loop safe.
bool ControlStep::follower_active(std::size_t i) const noexcept {
  const auto& d = sup_.drone(i);
  return d.airborne && d.tracked && !d.retired && sup_.drone(leader_).tracked;
}

// A follower daemon's state for the leader's daemon: per drone its leader-frame position (eq. 2,
// as FormationSwitch plans with), its commanded slot, active; the switch it holds; its own
// form-up's time left. The leader's daemon fills it too: its own followers (its leader not
// active), which its share carries. Control-loop safe.
void ControlStep::fill_follower_state(Outputs& out) const noexcept {
  core::FollowerSample& f = out.follower;
  std::snprintf(f.daemon_id, sizeof f.daemon_id, "%s", cfg_->dds.daemon_id.c_str());
  f.seq = tick_;
  f.tick_ns = now_ns_;  // the bridge sends age_at_send = its send time - this
  f.n = std::min(n_, core::kMaxDaemonDrones);
  f.switch_ack = held_id_;
  f.formup_wait =
      formup_wait_ && held_id_ == 0 && fs_.phase() == FormationSwitch::Phase::formup_held;
  f.formup_left_s = std::min(fs_.formup_left(last_t_), core::kMaxFormupLeft_s);
  const auto& L = sup_.drone(leader_);
  const core::Pose leader{L.position, core::quat_from_yaw(L.yaw), L.yaw};
  for (std::size_t i = 0; i < f.n; ++i) {
    const auto& d = sup_.drone(i);
    core::FollowerDrone& o = f.drone[i];
    std::snprintf(o.name, sizeof o.name, "%s", own_names_[i].c_str());
    const core::Vec3 l = core::to_leader_frame(leader, d.position);
    o.lx = l.x();
    o.ly = l.y();
    o.dz = l.z();
    o.slot = cur_slot_[i];
    o.active = i != leader_ && follower_active(i);  // a leader's daemon's leader: not one
  }
}

// ---- The form-up across daemons (core/cross_switch.hpp) ----

// The follower daemons' latest states in the listed order (never received: none, not fresh).
std::span<const core::FollowerSample> ControlStep::listed_followers() const noexcept {
  return std::span(followers_.data(),
                   std::min(cfg_->dds.follower_daemons.size(), followers_.size()));
}

// The leader's daemon, its fleet taking_off -> forming: its followers hold where they took off
// while it waits (kFormupReady_s; up to kFormupReadyMax_s while they come) for every follower
// daemon to hold its drones for the joint form-up (the share's mark since the takeoff told them).
// Control-loop safe.
void ControlStep::begin_cross_formup(double t, Outputs& out) noexcept {
  fs_.hold_formup(sup_, leader_, cur_slot_);
  const auto& L = sup_.drone(leader_);
  lead_hold_ = true;  // where it took off, at its takeoff height: advance_leader_hold
  lead_at_ = L.position;
  lead_yaw_ = L.yaw;
  xf_ = CrossFormup::ready_wait;
  xf_since_ = t;
  acks_ = core::AckBook{};
  shared_ = core::SharedSwitch{};
  shared_.formup = true;
  event(out, -1, "formup", "holding for the follower daemons: one form-up for all of them");
}

// The leader's daemon's leader while a form-up across daemons is pending (from its fleet's
// `forming` until the form-up is flown, dropped to A's own plan included, or held): it waits
// where it took off (lead_at_, at its takeoff height) instead of flying to its trajectory's
// start, and the fleet stays `forming` (the supervisor's trajectory command, applied each tick,
// keeps the trajectory clock at 0: no trajectory acceleration is shared meanwhile). So the
// leader frame stands still in the world while A's followers hold in it and B's drones still
// climb where they stand (world): the starts the joint plan takes are where everyone is. Then
// the forming is restarted once (form_up_s to fly to its start, as after a takeoff); the
// followers go with it in its frame, each in its slot or, held (CrossFormup::held: everyone
// holds where they took off, in the leader frame), as a rigid body: the leader's move changes
// no distance between them. No follower daemon listed (cross_ false): never. Control-loop safe.
void ControlStep::advance_leader_hold(double t, Outputs& out) noexcept {
  if (!lead_hold_) return;
  const FleetState st = sup_.state();
  if (xf_ == CrossFormup::none || xf_ == CrossFormup::held) {
    lead_hold_ = false;
    if (st == FleetState::forming)
      event(out, -1, "formup",
            xf_ == CrossFormup::held
                ? "the leader goes on to its trajectory's start: the followers hold in its frame"
                : "the form-up flown: the leader goes on to its trajectory's start");
  }
  if (st != FleetState::forming) return;
  core::Command c;
  c.kind = core::CommandKind::trajectory;  // forming from now: the clock stays 0
  sup_.apply(c, t);
}

// The leader waits where it took off (advance_leader_hold). Control-loop safe.
bool ControlStep::leader_waits() const noexcept {
  return lead_hold_ && sup_.state() == FleetState::forming;
}

// The leader's daemon, every tick: the mark while taking off; the wait for the follower
// daemons (all wait -> the joint plan is asked: FormationSwitch::request_formup joint; one does
// not within kFormupReady_s and is silent or flies its own form-up, or not within
// kFormupReadyMax_s -> formup_fallback); the end of the flown paths. Control-loop safe.
void ControlStep::advance_cross_formup(double t, Outputs& out) noexcept {
  if (xf_ == CrossFormup::none) {
    if (sup_.state() == FleetState::taking_off && shared_.id == 0)
      shared_.formup = true;  // the mark: the follower daemons hold for this one
    else if (shared_.id == 0 && shared_.formup)
      shared_ = core::SharedSwitch{};
    return;
  }
  const FormationSwitch::Phase ph = fs_.phase();
  if (ph == FormationSwitch::Phase::idle || xf_ == CrossFormup::flying) {
    // Flown, or the fleet is down: the form-up is over (a shared one withdrawn).
    if (ph == FormationSwitch::Phase::formup_flying) return;
    if (xf_ != CrossFormup::flying) acks_ = core::AckBook{};  // a form-up's (none after a go)
    xf_ = CrossFormup::none;
    if (shared_.formup) shared_ = core::SharedSwitch{};
    return;
  }
  if ((xf_ == CrossFormup::planning || xf_ == CrossFormup::fallback) &&
      ph == FormationSwitch::Phase::formup_held)
    return formup_held(out, "the fleet left forming/flying while the form-up was planned");
  if (xf_ != CrossFormup::ready_wait) return;
  const auto remote = listed_followers();
  std::size_t missing = 0;
  if (core::formup_ready(remote, remote.size(), t, &missing)) {
    if (fs_.request_formup(sup_, leader_, cur_slot_, formation_, plan_limits(), planner_, remote, t,
                           true)) {
      xf_ = CrossFormup::planning;
      return;
    }
    return formup_fallback(t, out, "the joint form-up was not asked (too many drones or busy)");
  }
  if (t - xf_since_ < core::kFormupReady_s) return;
  // Past kFormupReady_s, still waiting while every follower daemon is fresh and none flies a
  // form-up of its own: one whose drone is slow to take off (its takeoff reply came 20 s late
  // in a loaded two-daemon flight) is still taking off, and comes (up to kFormupReadyMax_s).
  const auto& ids = cfg_->dds.follower_daemons;
  char no[160];
  const bool coming =
      core::check_followers(remote, ids, t, core::kFollowerTimeout_s, no, sizeof no);
  const double waited = t - xf_since_;
  if (coming && waited < core::kFormupReadyMax_s) return;
  char why[104];
  if (coming)
    std::snprintf(why, sizeof why, "follower daemon %.31s did not wait for the form-up in %.1f s",
                  missing < ids.size() ? ids[missing].c_str() : "?", waited);
  else
    std::snprintf(why, sizeof why, "no joint form-up (%.80s)", no);
  formup_fallback(t, out, why);
}

// A held form-up plan is back. The joint one is shared (SharedSwitch with formup, a new switch
// id) and the acks are asked; A's own fallback plan is flown now if it clears every follower
// daemon's drones (check_formup), else its followers hold. Control-loop safe.
void ControlStep::formup_planned(double t, Outputs& out) noexcept {
  const PlanResult& p = fs_.result();
  if (xf_ == CrossFormup::fallback) {
    if (!check_formup(t, out)) {
      xf_ = CrossFormup::held;
      return;
    }
    fs_.begin_formup(t);
    xf_ = CrossFormup::flying;
    event(out, -1, "formup", "its own followers form up alone: clear of the follower daemons'");
    return;
  }
  if (xf_ != CrossFormup::planning) return;
  const auto remote = listed_followers();
  const int f = p.formation >= 0 ? p.formation : formation_;
  core::share_plan(
      p, remote, n_, ++switch_id_,
      cfg_->formations.empty() ? "" : cfg_->formations[static_cast<std::size_t>(f)].name.c_str(),
      shared_);
  shared_.formup = true;
  acks_ = core::open_acks(switch_id_, remote, t);
  xf_ = CrossFormup::acking;
  char text[104];
  std::snprintf(text, sizeof text, "form-up %u planned for %zu drones here and there: %zu acks",
                static_cast<unsigned>(switch_id_), p.n, acks_.n);
  event(out, -1, "formup", text);
}

// The leader's daemon: the shared form-up starts when every follower daemon acked it (as a
// switch: kSwitchLead_s ahead, so that the go reaches them first); no ack within kAckTimeout_s,
// or one dropped -> formup_fallback (the shared one withdrawn: nobody flies it). No supervisor
// command: a form-up flies in forming/flying. Control-loop safe.
void ControlStep::advance_formup_acks(double t, Outputs& out) noexcept {
  if (fs_.phase() != FormationSwitch::Phase::formup_held) {  // the fleet is down
    acks_ = core::AckBook{};
    shared_ = core::SharedSwitch{};
    xf_ = CrossFormup::none;
    return;
  }
  std::size_t missing = 0;
  const core::AckVerdict v =
      core::take_acks(acks_, listed_followers(), t, core::kAckTimeout_s, &missing);
  if (v == core::AckVerdict::waiting) return;
  if (v == core::AckVerdict::timed_out || v == core::AckVerdict::dropped) {
    char why[160];
    const auto& ids = cfg_->dds.follower_daemons;
    core::ack_refusal(why, sizeof why, missing < ids.size() ? ids[missing].c_str() : "?", acks_.id,
                      core::kAckTimeout_s, v == core::AckVerdict::dropped, "form-up");
    return formup_fallback(t, out, why);
  }
  shared_.go = true;
  shared_.start_s = t + core::kSwitchLead_s;
  acks_ = core::AckBook{};
  fs_.begin_formup(shared_.start_s);
  xf_ = CrossFormup::flying;
  const PlanResult& p = fs_.plan();
  char text[104];
  std::snprintf(text, sizeof text, "form-up %u across %zu daemons: %d ms, min separation %d mm",
                static_cast<unsigned>(shared_.id), cfg_->dds.follower_daemons.size() + 1,
                static_cast<int>(p.total_duration_s * 1000),
                static_cast<int>(p.min_separation_m * 1000));
  event(out, -1, "formup", text);
}

// No joint form-up (`why`): the shared one is withdrawn (the follower daemons keep holding their
// drones where they took off). With every follower daemon's state fresh, its own followers'
// form-up is planned with their drones as fixed points (checked in formup_planned); a silent
// one's drones are nowhere known: its followers hold. A follower daemon flying a form-up of its
// own (it never saw the mark) passes: its drones are known, and holding A's followers for it
// would end every switch of the flight. Control-loop safe.
void ControlStep::formup_fallback(double t, Outputs& out, const char* why) noexcept {
  acks_ = core::AckBook{};
  shared_ = core::SharedSwitch{};
  const auto remote = listed_followers();
  char text[160];
  char silent[160];
  if (!core::check_followers(remote, cfg_->dds.follower_daemons, t, core::kFollowerTimeout_s,
                             silent, sizeof silent, true)) {  // B's own form-up: known, passes
    std::snprintf(text, sizeof text, "%.60s: holding (%.60s)", silent, why);
    return formup_held(out, text);
  }
  if (!fs_.request_formup(sup_, leader_, cur_slot_, formation_, plan_limits(), planner_, remote, t,
                          false)) {
    std::snprintf(text, sizeof text, "%.80s; its own form-up was not asked: holding", why);
    return formup_held(out, text);
  }
  xf_ = CrossFormup::fallback;
  std::snprintf(text, sizeof text, "%.80s: its own followers alone, if clear of the others'", why);
  event(out, -1, "formup", text);
}

// The leader's daemon's followers hold where they took off (FormationSwitch formup_held) until
// the fleet is down; `why` goes to the events and the status alert. Control-loop safe.
void ControlStep::formup_held(Outputs& out, const char* why) noexcept {
  xf_ = CrossFormup::held;
  event(out, -1, "formup", why);
  set_field(alert_, why);
}

// A follower daemon holding its drones where they took off for the leader daemon's form-up
// (the share's mark seen since its start): a shared form-up (formup set) is checked
// (core::check_shared_switch), held and acked, and flown from its go's start
// (core::shared_start_time). Stale, withdrawn, or a go late or out of bounds (as a switch's):
// dropped, the drones keep holding, alert. No form-up within kFormupWait_s: alert (still
// waiting). Control-loop safe.
void ControlStep::follow_formup(double t, Outputs& out) noexcept {
  const core::SharedSwitch& sw = remote_sample_.sw;
  const bool fresh = remote_fresh(t);
  char text[104];
  if (held_id_ != 0) {
    if (!fresh) return drop_formup(out, "the share is stale");
    if (sw.id != held_id_ || !sw.formup)
      return drop_formup(out, "withdrawn by the leader's daemon");
    if (!sw.go) return;
    const double start = core::shared_start_time(remote_sample_);
    if (start < t - core::kMaxGoLate_s) {
      std::snprintf(text, sizeof text, "its go came %.2f s after its start", t - start);
      return drop_formup(out, text);
    }
    if (sw.start_offset_s < core::kMinStartOffset_s ||
        sw.start_offset_s > core::kMaxStartOffset_s) {
      std::snprintf(text, sizeof text, "start offset %.2f s outside [%.1f, %.1f] s",
                    sw.start_offset_s, core::kMinStartOffset_s, core::kMaxStartOffset_s);
      return drop_formup(out, text);
    }
    fs_.begin_formup(start);
    std::snprintf(text, sizeof text, "form-up %u: flown with the leader's daemon",
                  static_cast<unsigned>(held_id_));
    event(out, -1, "formup", text);
    return;
  }
  if (!formup_wait_) return;  // refused or dropped: holding
  if (!formup_alerted_ && t - formup_since_ > core::kFormupWait_s) {
    formup_alerted_ = true;
    std::snprintf(text, sizeof text,
                  "no form-up from the leader's daemon in %.0f s: holding where they took off",
                  core::kFormupWait_s);
    event(out, -1, "formup", text);
    set_field(alert_, text);
  }
  if (!fresh || !sw.formup || sw.id == 0 || sw.id == done_id_) return;
  for (std::size_t i = 0; i < n_; ++i) active_[i] = follower_active(i);
  char why[160];
  if (!core::check_shared_switch(sw, own_names_, std::span<const bool>(active_.get(), n_), why,
                                 sizeof why)) {
    done_id_ = sw.id;
    formup_wait_ = false;
    std::snprintf(text, sizeof text, "form-up refused: %.60s: holding", why);
    event(out, -1, "formup", text);
    set_field(alert_, text);
    return;
  }
  PlanResult& p = fs_.hold_buffer();
  core::plan_from_shared(sw, own_names_, p);
  p.formation = formation_;
  held_id_ = sw.id;
  std::snprintf(text, sizeof text, "form-up %u held: acknowledged (%zu drones here)",
                static_cast<unsigned>(held_id_), p.n);
  event(out, -1, "formup", text);
}

// A follower daemon's own form-up (it never saw the leader daemon's mark: a late join, or a
// leader's daemon that does not list it), when its fleet reaches `forming` (after the climb):
// each active drone's straight way from where it is to its slot, leader frame (eq. 2) at this
// tick, is checked against fixed points (core::check_join): the leader (the origin) and the
// leader daemon's followers of its latest share, each where it is and at its slot. Its own
// drones are not checked against each other here (its form-up plan keeps them apart). Closer
// than safety.min_separation_m to one: no form-up; its drones hold where they are in the leader
// frame (FormationSwitch formup_held, as a dropped joint form-up), with an event "formup" and
// the status alert naming the drones and the distance ("form-up not flown: uav4 would pass
// 0.31 m from a's uav2 (its slot) (min 0.50 m): holding"). The share carries the first
// core::kMaxDaemonDrones of the leader daemon's drones; one without followers: the leader
// only. Control-loop safe.
bool ControlStep::join_clear(Outputs& out) noexcept {
  const auto& L = sup_.drone(leader_);
  const core::Pose leader{L.position, core::quat_from_yaw(L.yaw), L.yaw};
  const core::RemoteLeaderSample& s = remote_sample_;
  const double sep = cfg_->safety.min_separation_m;
  core::Vec3 fixed[1 + 2 * core::kMaxDaemonDrones];
  int owner[1 + 2 * core::kMaxDaemonDrones];  // the share's follower of each point (-1: leader)
  std::size_t m = 0;
  fixed[m] = core::Vec3::Zero();
  owner[m++] = -1;
  for (std::size_t j = 0; j < std::min(s.n_followers, core::kMaxDaemonDrones); ++j) {
    const core::FollowerDrone& f = s.follower[j];
    if (!f.active) continue;
    fixed[m] = core::Vec3(f.lx, f.ly, f.dz);  // where it is ...
    owner[m++] = static_cast<int>(j);
    fixed[m] = core::Vec3(f.slot.lx, f.slot.ly, f.slot.dz);  // ... and its slot
    owner[m++] = static_cast<int>(j);
  }
  core::JoinClearance worst;
  worst.distance_m = 1e9;
  int who = -1;
  for (std::size_t i = 0; i < n_; ++i) {
    if (!follower_active(i)) continue;
    const core::Vec3 from = core::to_leader_frame(leader, sup_.drone(i).position);
    const core::Vec3 to(cur_slot_[i].lx, cur_slot_[i].ly, cur_slot_[i].dz);
    const core::JoinClearance c = core::check_join(std::span(&from, 1), std::span(&to, 1),
                                                   std::span<const core::Vec3>(fixed, m), sep);
    if (!c.clear && (who < 0 || !(c.distance_m >= worst.distance_m))) {
      worst = c;
      who = static_cast<int>(i);
    }
  }
  if (who < 0) return true;
  const int p = worst.point;
  const int j = p >= 0 ? owner[p] : -1;
  const bool at_slot = p > 0 && p % 2 == 0;  // points 1, 3, ...: where; 2, 4, ...: the slot
  char other[80];
  if (p < 0 || j < 0)
    std::snprintf(other, sizeof other, "the leader %.20s", cfg_->leader.c_str());
  else
    std::snprintf(other, sizeof other, "%.20s's %.20s (%s)", s.source,
                  s.follower[static_cast<std::size_t>(j)].name,
                  at_slot ? "its slot" : "where it is");
  const long cm = std::isfinite(worst.distance_m)
                      ? std::lround(std::clamp(worst.distance_m, 0.0, 999.0) * 100.0)
                      : -1;
  char text[192];
  if (cm < 0)
    std::snprintf(text, sizeof text,
                  "form-up not flown: the way of %.20s to its slot is unknown: holding",
                  drone_name(who));
  else
    std::snprintf(text, sizeof text,
                  "form-up not flown: %.20s would pass %ld.%02ld m from %.60s (min %.2f m): "
                  "holding",
                  drone_name(who), cm / 100, cm % 100, other, sep);
  fs_.hold_formup(sup_, leader_, cur_slot_);
  event(out, who, "formup", text);
  set_field(alert_, text);
  return false;
}

// A follower daemon's held form-up dropped (`why`): its drones keep holding where they took
// off, alert; not waited for again this flight. Control-loop safe.
void ControlStep::drop_formup(Outputs& out, const char* why) noexcept {
  char text[104];
  std::snprintf(text, sizeof text, "form-up %u dropped: %.50s: holding",
                static_cast<unsigned>(held_id_), why);
  event(out, -1, "formup", text);
  set_field(alert_, text);
  done_id_ = held_id_;
  held_id_ = 0;
  formup_wait_ = false;
}

void ControlStep::step(const Snapshot& s, double t, Outputs& out) noexcept {
  control(s, t, out);
  record(s, out);
}

void ControlStep::control(const Snapshot& s, double t, Outputs& out) noexcept {
  now_ns_ = s.now_ns;
  ++tick_;
  const double dt = stepped_ ? std::clamp(t - last_t_, 0.0, 0.2) : 0.0;
  last_t_ = t;
  stepped_ = true;
  out.n_replies = 0;
  out.n_logs = 0;
  out.dropped_logs = 0;

  take_inputs(s, out);
  if (remote_) remote_rules(s);
  reference_rules(s, t);
  sup_.clear_events();
  sup_.step(inputs_, t);
  if (remote_) follow_remote(t, out);
  if (cross_ && !s.followers.empty()) {
    n_followers_ = std::min(s.followers.size(), followers_.size());
    std::copy_n(s.followers.begin(), n_followers_, followers_.begin());
  }
  for (const OpRequest& r : s.requests) handle(r, t, out);
  if (prev_state_ == FleetState::taking_off && sup_.state() == FleetState::forming) {
    if (cross_) {
      begin_cross_formup(t, out);
    } else if (remote_ && formup_mark_) {  // the leader's daemon plans it: held until its go
      fs_.hold_formup(sup_, leader_, cur_slot_);
      formup_wait_ = true;
      formup_since_ = t;
      formup_alerted_ = false;
      event(out, -1, "formup", "holding where they took off for the leader daemon's form-up");
    } else if (!remote_ || join_clear(out)) {
      fs_.request_formup(sup_, leader_, cur_slot_, formation_, plan_limits(), planner_);
    }
  }
  prev_state_ = sup_.state();
  poll_plan(t, out);
  if (cross_) advance_cross_formup(t, out);
  if (cross_) advance_leader_hold(t, out);
  if (cross_) advance_acks(t, out);
  if (remote_) follow_switch(t, out);
  fs_.advance(sup_.state(), t, cur_slot_, formation_);
  advance_identify(t, out);
  for (std::size_t i = 0; i < n_; ++i) control_drone(i, t, dt, out);
}

// The records in the order step() always wrote them: each drone's tick record, then the link and
// supervisor events of the tick.
void ControlStep::record(const Snapshot& s, Outputs& out) noexcept {
  take_views(s, out);
  for (std::size_t i = 0; i < n_; ++i)
    record_drone(out, i,
                 drone_record(sup_.drone(i), inputs_[i], i == leader_, law_out_[i], out.rc[i]),
                 now_ns_, tick_, sup_.state());
  log_events(s, last_t_, out);
  fill_fleet(out);
  if (cross_) out.shared_switch = shared_;
  // A leader's daemon (DDS on): its own followers, for its share (a late join checks them).
  if (remote_ || cfg_->dds.enabled) fill_follower_state(out);
}

}  // namespace skein::daemon
