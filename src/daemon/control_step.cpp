// The per-tick step: the orchestrator of the flight path's rooms (see control_step.hpp).
#include "skein/daemon/control_step.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>

#include "skein/core/frames.hpp"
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
  const bool waits = i == leader_ && st.mode == DroneMode::track && leader_waits();
  if (waits) {
    sp.target = core::Target{};  // where it took off, still (advance_leader_hold)
    sp.target.position = lead_at_;
    sp.target.yaw = lead_yaw_;
    ref_target_ = lead_at_;  // an external reference is flown from here once the wait ends
    ref_yaw_ = lead_yaw_;
  }
  // The external reference, unless the leader waits for a form-up across daemons (issue 15: it
  // waits at its takeoff point like the built-in trajectories; the reference's age counts from
  // `flying`, reference_rules).
  if (!waits && i == leader_ && trajectory_ == kExternalTrajectory && st.mode == DroneMode::track) {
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

void ControlStep::step(const Snapshot& s, double t, Outputs& out) noexcept {
  control(s, t, out);
  record(s, out);
}

void ControlStep::control(const Snapshot& s, double t, Outputs& out) noexcept {
  control_fleet(s, t, out);
  control_drones(0, n_, out);
}

void ControlStep::control_drones(std::size_t begin, std::size_t end, Outputs& out) noexcept {
  for (std::size_t i = begin; i < std::min(end, n_); ++i) control_drone(i, last_t_, dt_, out);
}

void ControlStep::control_fleet(const Snapshot& s, double t, Outputs& out) noexcept {
  now_ns_ = s.now_ns;
  ++tick_;
  const double dt = stepped_ ? std::clamp(t - last_t_, 0.0, 0.2) : 0.0;
  dt_ = dt;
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
