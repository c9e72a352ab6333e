#include "skein/daemon/control_loop.hpp"

#include "skein/config/loader.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <time.h>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "skein/core/assignment.hpp"
#include "skein/core/formation.hpp"
#include "skein/core/frames.hpp"
#include "skein/core/trajectory.hpp"
#include "skein/daemon/flight_log.hpp"

namespace skein::daemon {

using core::DroneMode;
using core::FleetState;

// ---- planning ---------------------------------------------------------------------------

PlanResult plan_switch(const PlanRequest& req) noexcept {
  PlanResult res;
  res.op_id = req.op_id;
  res.formation = req.formation;
  try {
    if (req.n > kMaxDrones || req.m > kMaxDrones) {
      set_field(res.reason, "formation switch: too many followers");
      return res;
    }
    if (req.n > req.m) {
      std::snprintf(res.reason, sizeof res.reason,
                    "formation switch: %zu followers but the formation has %zu slots", req.n,
                    req.m);
      return res;
    }
    core::Formation target;
    target.slots.assign(req.target, req.target + req.m);
    std::vector<core::Vec3> current;
    for (std::size_t k = 0; k < req.n; ++k)
      current.emplace_back(req.current[k][0], req.current[k][1], req.current[k][2]);
    core::Assignment a;
    if (req.assign) a = core::assign_slots(current, target);
    if (!a.ok()) {
      std::snprintf(res.reason, sizeof res.reason, "slot assignment failed: %s", a.error.c_str());
      return res;
    }
    std::vector<core::Slot> start(req.start, req.start + req.n), end;
    for (std::size_t k = 0; k < req.n; ++k)
      end.push_back(req.target[req.assign ? static_cast<std::size_t>(a.slot_of[k]) : k]);
    core::TransitionOptions opt;
    opt.duration = req.duration_s > 0 ? req.duration_s : 3.0;
    // A minimum-jerk path of length D over T peaks at 1.875 D / T: a long path gets the time
    // that keeps it under max_speed_mps (one duration for all, so the paths stay in step).
    if (req.max_speed_mps > 0)
      for (std::size_t k = 0; k < req.n; ++k) {
        const core::Slot& s0 = start[k];
        const core::Slot& s1 = end[k];
        const double d = std::hypot(s1.lx - s0.lx, s1.ly - s0.ly, s1.dz - s0.dz);
        opt.duration = std::max(opt.duration, 1.875 * d / req.max_speed_mps);
      }
    opt.min_separation = req.min_separation_m;
    const core::TransitionPlan plan = core::plan_transition(start, end, opt);
    if (!plan.feasible) {
      std::snprintf(res.reason, sizeof res.reason, "no safe transition: %s", plan.error.c_str());
      return res;
    }
    res.n = req.n;
    for (std::size_t k = 0; k < req.n; ++k) {
      res.drone[k] = req.drone[k];
      res.path[k] = plan.paths[k];
    }
    res.total_duration_s = plan.total_duration;
    res.min_separation_m = plan.min_separation;
    res.feasible = true;
  } catch (const std::exception& e) {
    std::snprintf(res.reason, sizeof res.reason, "formation switch planning failed: %s", e.what());
  }
  return res;
}

bool InlinePlanner::submit(const PlanRequest& req) noexcept {
  if (ready_) return false;
  *result_ = plan_switch(req);
  ready_ = true;
  return true;
}

bool InlinePlanner::poll(PlanResult& out) noexcept {
  if (!ready_) return false;
  out = *result_;
  ready_ = false;
  return true;
}

ThreadPlanner::ThreadPlanner() {
  worker_ = std::thread([this] {
    auto req = std::make_unique<PlanRequest>();
    auto res = std::make_unique<PlanResult>();
    while (!stop_.load(std::memory_order_acquire)) {
      if (in_.pop(*req)) {
        *res = plan_switch(*req);
        while (!out_.push(*res) && !stop_.load(std::memory_order_acquire)) {
          timespec ts{0, 2'000'000};
          nanosleep(&ts, nullptr);
        }
      } else {
        timespec ts{0, 2'000'000};
        nanosleep(&ts, nullptr);
      }
    }
  });
}

ThreadPlanner::~ThreadPlanner() {
  stop_.store(true, std::memory_order_release);
  if (worker_.joinable()) worker_.join();
}

bool ThreadPlanner::submit(const PlanRequest& req) noexcept {
  return in_.push(req);
}
bool ThreadPlanner::poll(PlanResult& out) noexcept {
  return out_.pop(out);
}

// ---- config helpers ---------------------------------------------------------------------

void resolve_generated_formations(config::Config& cfg) {
  std::vector<std::string> followers;
  for (const auto& d : cfg.drones)
    if (d.name != cfg.leader) followers.push_back(d.name);
  const int n = static_cast<int>(followers.size());
  for (auto& f : cfg.formations) {
    if (f.shape == config::FormationShape::listed) {
      if (f.drones.size() != f.slots.size())
        throw std::invalid_argument("formation '" + f.name + "': drones and slots differ in count");
      continue;
    }
    const core::Formation g = config::generate_formation(f, n);
    if (g.slots.size() != followers.size())
      throw std::invalid_argument("formation '" + f.name + "': generator made " +
                                  std::to_string(g.slots.size()) + " slots for " +
                                  std::to_string(n) + " followers");
    f.drones = followers;
    f.slots = g.slots;
    f.shape = config::FormationShape::listed;
  }
}

core::SupervisorParams supervisor_params(const config::Config& cfg) {
  const auto& s = cfg.safety;
  core::SupervisorParams p;
  p.mocap_hover_timeout_s = s.mocap_hover_timeout_s;
  p.mocap_land_timeout_s = s.mocap_land_timeout_s;
  p.leader_hold_timeout_s = s.leader_hold_timeout_s;
  p.leader_land_timeout_s = s.leader_land_timeout_s;
  p.geofence_min = s.geofence_min;
  p.geofence_max = s.geofence_max;
  p.geofence_lookahead_s = s.geofence_lookahead_s;
  p.min_separation_m = s.min_separation_m;
  p.battery_floor_pct = s.battery_floor_pct;
  p.max_speed_mps = s.max_speed_mps;
  p.max_tilt_rad = s.max_tilt_rad;
  p.form_up_s = cfg.control.form_up_s;
  p.takeoff_timeout_s = std::max(25.0, 1.25 * cfg.tello.takeoff_timeout_s);
  return p;
}

core::LawGains law_gains(const config::ControlConfig& c) {
  core::LawGains g;
  g.xy = c.xy;
  g.z = c.z;
  g.yaw = c.yaw;
  g.leader_feedforward = c.leader_feedforward;
  g.ff_rc_per_mps = c.feedforward_gain;
  return g;
}

// ---- the pure step ----------------------------------------------------------------------

namespace {
std::vector<std::string> names_of(const config::Config& c) {
  std::vector<std::string> v;
  for (const auto& d : c.drones) v.push_back(d.name);
  return v;
}
std::size_t leader_of(const config::Config& c) {
  const int i = c.drone_index(c.leader);
  if (i < 0) throw std::invalid_argument("leader '" + c.leader + "' is not a drone");
  return static_cast<std::size_t>(i);
}
bool same_drones(const config::Config& a, const config::Config& b) noexcept {
  if (a.drones.size() != b.drones.size() || a.leader != b.leader) return false;
  for (std::size_t i = 0; i < a.drones.size(); ++i) {
    const auto &x = a.drones[i], &y = b.drones[i];
    if (x.name != y.name || x.ip != y.ip || x.body_id != y.body_id || x.body_name != y.body_name)
      return false;
  }
  return true;
}
}  // namespace

ControlStep::ControlStep(std::unique_ptr<config::Config> cfg, Planner& planner)
    : planner_(planner),
      n_(cfg ? cfg->drones.size() : 0),
      leader_(cfg ? leader_of(*cfg) : 0),
      sup_(cfg ? supervisor_params(*cfg) : core::SupervisorParams{},
           cfg ? names_of(*cfg) : std::vector<std::string>{}, leader_) {
  if (!cfg) throw std::invalid_argument("ControlStep: no config");
  if (n_ == 0 || n_ > kMaxDrones)
    throw std::invalid_argument("ControlStep: drone count must be 1.." +
                                std::to_string(kMaxDrones));
  if (cfg->formations.size() > kMaxFormations)
    throw std::invalid_argument("ControlStep: at most " + std::to_string(kMaxFormations) +
                                " formations");
  resolve_generated_formations(*cfg);
  cfg_ = std::move(cfg);
  gains_ = law_gains(cfg_->control);
  table_.assign(kMaxFormations * n_, core::Slot{});
  cur_slot_.assign(n_, core::Slot{});
  law_.assign(n_, core::LawState{});
  prev_mode_.assign(n_, DroneMode::off);
  inputs_.assign(n_, core::DroneInput{});
  plan_index_.assign(n_, -1);
  start_slot_.assign(n_, core::Slot{});
  plan_req_ = std::make_unique<PlanRequest>();
  plan_ = std::make_unique<PlanResult>();
  plan_in_ = std::make_unique<PlanResult>();
  char why[160];
  if (!load_tables(*cfg_, true, why, sizeof why)) throw std::invalid_argument(why);
  formation_ = std::max(0, find_formation(*cfg_, ""));
  trajectory_ = std::max(0, find_trajectory(*cfg_, ""));
  if (!cfg_->formations.empty())
    for (std::size_t i = 0; i < n_; ++i)
      cur_slot_[i] = table_[static_cast<std::size_t>(formation_) * n_ + i];
}

ControlStep::~ControlStep() = default;

Outputs ControlStep::make_outputs() const {
  Outputs o;
  o.rc.assign(n_, tello::RcCommand{});
  o.actions.assign(n_, ActionOut{});
  o.views.assign(n_, DroneView{});
  o.replies.assign(kMaxOpsPerTick + 4, OpReply{});
  // Per drone: its tick record and, once a second, its "link" quality event.
  o.logs.assign(2 * n_ + core::Supervisor::kMaxEvents + 2 * kMaxOpsPerTick + 8, LogRecord{});
  return o;
}

bool ControlStep::load_tables(const config::Config& c, bool commit, char* why,
                              std::size_t n) noexcept {
  if (c.formations.size() > kMaxFormations) {
    std::snprintf(why, n, "more than %zu formations", kMaxFormations);
    return false;
  }
  for (std::size_t f = 0; f < c.formations.size(); ++f) {
    const auto& spec = c.formations[f];
    if (spec.shape != config::FormationShape::listed || spec.drones.size() != spec.slots.size()) {
      std::snprintf(why, n, "formation '%s' is not resolved to listed slots", spec.name.c_str());
      return false;
    }
    for (std::size_t k = 0; k < spec.drones.size(); ++k)
      if (c.drone_index(spec.drones[k]) < 0) {
        std::snprintf(why, n, "formation '%s' names unknown drone '%s'", spec.name.c_str(),
                      spec.drones[k].c_str());
        return false;
      }
  }
  if (!commit) return true;
  std::fill(table_.begin(), table_.end(), core::Slot{});
  for (std::size_t f = 0; f < c.formations.size(); ++f) {
    const auto& spec = c.formations[f];
    for (std::size_t k = 0; k < spec.drones.size(); ++k)
      table_[f * n_ + static_cast<std::size_t>(c.drone_index(spec.drones[k]))] = spec.slots[k];
  }
  return true;
}

int ControlStep::find_formation(const config::Config& c, const char* name) const noexcept {
  const char* want = (name && *name) ? name : c.default_formation.c_str();
  for (std::size_t f = 0; f < c.formations.size(); ++f)
    if (c.formations[f].name == want) return static_cast<int>(f);
  return -1;
}

int ControlStep::find_trajectory(const config::Config& c, const char* name) const noexcept {
  const char* want = (name && *name) ? name : c.default_trajectory.c_str();
  for (std::size_t f = 0; f < c.trajectories.size(); ++f)
    if (c.trajectories[f].name == want) return static_cast<int>(f);
  return -1;
}

int ControlStep::drone_by_name(const char* name) const noexcept {
  for (std::size_t i = 0; i < n_; ++i)
    if (cfg_->drones[i].name == name) return static_cast<int>(i);
  return -1;
}

LogRecord* ControlStep::log(Outputs& out) noexcept {
  if (out.n_logs >= out.logs.size()) {
    ++out.dropped_logs;
    return nullptr;
  }
  LogRecord* r = &out.logs[out.n_logs++];
  *r = LogRecord{};
  r->t_ns = now_ns_;
  r->tick = tick_;
  return r;
}

void ControlStep::event(Outputs& out, std::int64_t now_ns, int drone, const char* kind,
                        const char* text) noexcept {
  LogRecord* r = log(out);
  if (!r) return;
  r->type = LogRecord::Type::event;
  r->t_ns = now_ns;
  r->drone = drone < 0 ? kFleetEvent : static_cast<std::uint16_t>(drone);
  r->fleet_state = static_cast<std::uint8_t>(sup_.state());
  set_field(r->kind, kind);
  set_field(r->text, text);
}

void ControlStep::binding_event(Outputs& out, std::size_t i, const core::BindingState& b) noexcept {
  char why[200];
  core::describe(b, why, sizeof why);
  char text[sizeof why + 64];
  const char* name = cfg_->drones[i].name.c_str();
  if (b.bound() && b.id >= 0)
    std::snprintf(text, sizeof text, "%s %s (streaming id %d)", name, core::to_string(b.state),
                  static_cast<int>(b.id));
  else if (b.bound())
    std::snprintf(text, sizeof text, "%s %s", name, core::to_string(b.state));
  else
    std::snprintf(text, sizeof text, "%s %s", name, why);
  event(out, now_ns_, static_cast<int>(i), "binding", text);  // cut to the record's text field
}

void ControlStep::reply(Outputs& out, std::uint64_t id, bool ok, const char* text,
                        const config::Config* release) noexcept {
  char buf[160];
  std::snprintf(buf, sizeof buf, "%s %s", ok ? "accepted:" : "refused:", text);
  event(out, now_ns_, -1, "command", buf);
  if (out.n_replies >= out.replies.size()) return;  // cannot happen: sized for kMaxOpsPerTick
  OpReply& r = out.replies[out.n_replies++];
  r = OpReply{};
  r.id = id;
  r.accepted = ok;
  set_field(r.reason, text);
  r.release = release;
}

void ControlStep::handle(const OpRequest& r, double t, Outputs& out) noexcept {
  char why[160] = {};
  char msg[160] = {};
  core::Command c;
  auto run = [&](const char* ok_text) {
    if (!sup_.check(c, why)) {
      reply(out, r.id, false, why);
      return false;
    }
    sup_.apply(c, t);
    reply(out, r.id, true, ok_text);
    return true;
  };
  switch (r.kind) {
    case OpKind::start: {
      const int f = find_formation(*cfg_, r.arg);
      const int tr = find_trajectory(*cfg_, r.arg2);
      if (f < 0) {
        std::snprintf(why, sizeof why, "unknown formation '%s'", r.arg);
        reply(out, r.id, false, why);
        return;
      }
      if (tr < 0) {
        std::snprintf(why, sizeof why, "unknown trajectory '%s'", r.arg2);
        reply(out, r.id, false, why);
        return;
      }
      c.kind = core::CommandKind::start;
      std::snprintf(msg, sizeof msg, "starting: formation %s, trajectory %s",
                    cfg_->formations[static_cast<std::size_t>(f)].name.c_str(),
                    cfg_->trajectories[static_cast<std::size_t>(tr)].name.c_str());
      if (run(msg)) {
        formation_ = f;
        trajectory_ = tr;
        for (std::size_t i = 0; i < n_; ++i) {
          cur_slot_[i] = table_[static_cast<std::size_t>(f) * n_ + i];
          law_[i] = core::LawState{};
        }
        switch_active_ = false;
        plan_pending_ = false;
        formup_active_ = false;
        formup_pending_ = false;
      }
      return;
    }
    case OpKind::stop:
      c.kind = core::CommandKind::stop;
      run("landing all, then idle");
      return;
    case OpKind::hold:
      c.kind = core::CommandKind::hold;
      run("holding");
      return;
    case OpKind::emergency:
      c.kind = core::CommandKind::emergency;
      run("EMERGENCY: motors off");
      return;
    case OpKind::land: {
      c.kind = core::CommandKind::land;
      if (r.arg[0] != '\0') {
        c.drone = drone_by_name(r.arg);
        if (c.drone < 0) {
          std::snprintf(why, sizeof why, "unknown drone '%s'", r.arg);
          reply(out, r.id, false, why);
          return;
        }
        std::snprintf(msg, sizeof msg, "landing %s", r.arg);
      } else {
        std::snprintf(msg, sizeof msg, "landing all");
      }
      run(msg);
      return;
    }
    case OpKind::trajectory: {
      const int tr = r.arg[0] ? find_trajectory(*cfg_, r.arg) : -1;
      if (tr < 0) {
        std::snprintf(why, sizeof why, "unknown trajectory '%s'", r.arg);
        reply(out, r.id, false, why);
        return;
      }
      c.kind = core::CommandKind::trajectory;
      std::snprintf(msg, sizeof msg, "trajectory %s (forming up at its start first)", r.arg);
      if (run(msg)) trajectory_ = tr;
      return;
    }
    case OpKind::formation: {
      const int f = r.arg[0] ? find_formation(*cfg_, r.arg) : -1;
      if (f < 0) {
        std::snprintf(why, sizeof why, "unknown formation '%s'", r.arg);
        reply(out, r.id, false, why);
        return;
      }
      if (plan_pending_) {
        reply(out, r.id, false, "a formation switch is being planned");
        return;
      }
      if (formup_pending_ || formup_active_) {
        reply(out, r.id, false, "the followers are still forming up");
        return;
      }
      if (f == formation_ && !switch_active_) {
        std::snprintf(why, sizeof why, "already in formation %s", r.arg);
        reply(out, r.id, false, why);
        return;
      }
      c.kind = core::CommandKind::formation;
      if (!sup_.check(c, why)) {
        reply(out, r.id, false, why);
        return;
      }
      // Fill the plan request from the current poses; the planner thread does the rest.
      PlanRequest& q = *plan_req_;
      q.op_id = r.id;
      q.formation = f;
      q.n = 0;
      q.assign = true;
      const auto& L = sup_.drone(leader_);
      for (std::size_t i = 0; i < n_; ++i) {
        const auto& d = sup_.drone(i);
        if (i == leader_ || d.retired || !d.airborne || !d.tracked) continue;
        const core::Vec2 rel = core::world_to_body(
            core::Vec2(d.position.x() - L.position.x(), d.position.y() - L.position.y()), L.yaw);
        q.drone[q.n] = static_cast<int>(i);
        q.start[q.n] = cur_slot_[i];
        q.current[q.n][0] = rel.x();
        q.current[q.n][1] = rel.y();
        q.current[q.n][2] = d.position.z() - L.position.z();
        ++q.n;
      }
      const auto& spec = cfg_->formations[static_cast<std::size_t>(f)];
      q.m = std::min(spec.slots.size(), kMaxDrones);
      for (std::size_t k = 0; k < q.m; ++k) q.target[k] = spec.slots[k];
      q.duration_s = cfg_->control.transition_s;
      q.max_speed_mps = cfg_->control.transition_max_speed_mps;
      q.min_separation_m = cfg_->safety.min_separation_m;
      if (!planner_.submit(q)) {
        reply(out, r.id, false, "the switch planner is busy");
        return;
      }
      plan_pending_ = true;
      pending_op_ = r.id;
      return;  // replied when the plan comes back
    }
    case OpKind::reload:
      handle_reload(r, out);
      return;
  }
  reply(out, r.id, false, "unknown request");
}

void ControlStep::handle_reload(const OpRequest& r, Outputs& out) noexcept {
  const config::Config* nc = r.new_config;
  char why[160] = {};
  if (!nc) {
    reply(out, r.id, false, "reload: no config");
    return;
  }
  const auto refuse = [&](const char* text) { reply(out, r.id, false, text, nc); };
  if (!same_drones(*cfg_, *nc)) return refuse("reload cannot change the drones or the leader");
  if (plan_pending_ || switch_active_ || formup_pending_)
    return refuse("reload refused during a formation switch or form-up");
  if (!load_tables(*nc, false, why, sizeof why)) return refuse(why);
  const FleetState st = sup_.state();
  const bool running = st != FleetState::idle && st != FleetState::landed;
  int f = -1, tr = -1;
  if (!cfg_->formations.empty())
    f = find_formation(*nc, cfg_->formations[static_cast<std::size_t>(formation_)].name.c_str());
  if (!cfg_->trajectories.empty())
    tr = find_trajectory(*nc,
                         cfg_->trajectories[static_cast<std::size_t>(trajectory_)].name.c_str());
  if (running && (f < 0 || tr < 0))
    return refuse("reload would remove the formation or trajectory in use");
  load_tables(*nc, true, why, sizeof why);
  gains_ = law_gains(nc->control);
  sup_.set_params(supervisor_params(*nc));
  formation_ = f >= 0 ? f : std::max(0, find_formation(*nc, ""));
  trajectory_ = tr >= 0 ? tr : std::max(0, find_trajectory(*nc, ""));
  if (!running && !nc->formations.empty())
    for (std::size_t i = 0; i < n_; ++i)
      cur_slot_[i] = table_[static_cast<std::size_t>(formation_) * n_ + i];
  const config::Config* old = cfg_.release();
  cfg_.reset(nc);
  reply(out, r.id, true, "reloaded: gains, formations, trajectories and limits swapped", old);
}

void ControlStep::submit_formup() noexcept {
  PlanRequest& q = *plan_req_;
  q.op_id = 0;
  q.formation = formation_;
  q.n = 0;
  q.assign = false;
  const auto& L = sup_.drone(leader_);
  for (std::size_t i = 0; i < n_; ++i) {
    const auto& d = sup_.drone(i);
    if (i == leader_ || d.retired || !d.airborne || !d.tracked) continue;
    const core::Vec2 rel = core::world_to_body(
        core::Vec2(d.position.x() - L.position.x(), d.position.y() - L.position.y()), L.yaw);
    core::Slot s;
    s.lx = rel.x();
    s.ly = rel.y();
    s.dz = cur_slot_[i].dz;  // altitude straight to the slot's: they are side by side already
    s.dyaw = cur_slot_[i].dyaw;
    start_slot_[i] = s;
    q.drone[q.n] = static_cast<int>(i);
    q.start[q.n] = s;
    q.current[q.n][0] = s.lx;
    q.current[q.n][1] = s.ly;
    q.current[q.n][2] = s.dz;
    q.target[q.n] = cur_slot_[i];
    ++q.n;
  }
  q.m = q.n;
  q.duration_s = cfg_->control.transition_s;
  q.max_speed_mps = cfg_->control.transition_max_speed_mps;
  q.min_separation_m = cfg_->safety.min_separation_m;
  // A busy planner (a stale switch plan queued) only loses the form-up plan: straight to slots.
  formup_pending_ = !plan_pending_ && planner_.submit(q);
}

void ControlStep::index_plan() noexcept {
  std::fill(plan_index_.begin(), plan_index_.end(), -1);
  for (std::size_t k = 0; k < plan_->n; ++k) {
    const int d = plan_->drone[k];
    if (d >= 0 && static_cast<std::size_t>(d) < n_)
      plan_index_[static_cast<std::size_t>(d)] = static_cast<int>(k);
  }
}

void ControlStep::poll_plan(double t, Outputs& out) noexcept {
  if (!planner_.poll(*plan_in_)) return;
  if (formup_pending_ && plan_in_->op_id == 0) {
    formup_pending_ = false;
    const FleetState st = sup_.state();
    if (!plan_in_->feasible) {
      char text[104];
      std::snprintf(text, sizeof text, "form-up unplanned (%.60s): straight to the slots",
                    plan_in_->reason);
      event(out, now_ns_, -1, "formup", text);
    } else if (st == FleetState::forming || st == FleetState::flying) {
      std::swap(plan_, plan_in_);
      formup_active_ = true;
      switch_start_ = t;
      index_plan();
    }
    return;
  }
  if (!plan_pending_ || plan_in_->op_id != pending_op_) return;  // stale (e.g. after a restart)
  plan_pending_ = false;
  const PlanResult& p = *plan_in_;
  if (!p.feasible) {
    reply(out, p.op_id, false, p.reason);
    return;
  }
  core::Command c;
  c.kind = core::CommandKind::formation;
  c.switch_duration_s = p.total_duration_s;
  char why[160];
  if (!sup_.check(c, why)) {
    reply(out, p.op_id, false, why);
    return;
  }
  sup_.apply(c, t);
  std::swap(plan_, plan_in_);
  begin_switch(t, out);
}

void ControlStep::begin_switch(double t, Outputs& out) noexcept {
  switch_active_ = true;
  formup_active_ = false;
  switch_start_ = t;
  index_plan();
  char msg[160];
  std::snprintf(msg, sizeof msg, "switching to %s: %d ms, min separation %d mm",
                cfg_->formations[static_cast<std::size_t>(plan_->formation)].name.c_str(),
                static_cast<int>(plan_->total_duration_s * 1000),
                static_cast<int>(plan_->min_separation_m * 1000));
  reply(out, plan_->op_id, true, msg);
}

void ControlStep::control(std::size_t i, double t, double dt, Outputs& out) noexcept {
  const auto& st = sup_.drone(i);
  if (st.mode != prev_mode_[i]) {
    law_[i] = core::LawState{};  // bumpless enough: a fresh PID for every new controlled mode
    prev_mode_[i] = st.mode;
  }
  const core::Pose self{st.position, core::quat_from_yaw(st.yaw), st.yaw};
  core::LawOutput lo;
  bool law = false;
  tello::RcCommand rc;
  switch (st.mode) {
    case DroneMode::track: {
      core::Target target;
      if (trajectory_ >= 0 && static_cast<std::size_t>(trajectory_) < cfg_->trajectories.size()) {
        const auto p = core::sample(cfg_->trajectories[static_cast<std::size_t>(trajectory_)],
                                    sup_.trajectory_time());
        target.position = p.position;
        target.yaw = p.yaw;
        target.velocity = p.velocity;
        target.yaw_rate = p.yaw_rate;
      } else {
        target.position = st.hold_position;
        target.yaw = st.hold_yaw;
      }
      lo = core::track_point(target, self, gains_, law_[i], dt);
      law = true;
      break;
    }
    case DroneMode::form: {
      const auto& L = sup_.drone(leader_);
      const core::Pose leader{L.position, core::quat_from_yaw(L.yaw), L.yaw};
      core::LeaderMotion motion;
      motion.velocity = L.velocity;
      core::Slot slot = cur_slot_[i];
      if ((switch_active_ || formup_active_) && plan_index_[i] >= 0)
        slot = core::sample(plan_->path[plan_index_[i]], t - switch_start_);
      else if (formup_pending_)
        slot = start_slot_[i];  // stay put (leader frame) until the form-up plan is back
      lo = core::follow(leader, &motion, self, slot, gains_, law_[i], dt);
      law = true;
      break;
    }
    case DroneMode::hold: {
      core::Target target;
      target.position = st.hold_position;
      target.yaw = st.hold_yaw;
      lo = core::track_point(target, self, gains_, law_[i], dt);
      law = true;
      break;
    }
    case DroneMode::keep_clear: {
      // Back off along the line from the other drone, aiming at twice the minimum separation
      // so that the retreat is brisk (the PID's output grows with that distance).
      core::Vec3 away = st.position - st.avoid_point;
      away.z() = 0.0;
      const double d = away.norm();
      away = d > 1e-6 ? core::Vec3(away / d) : core::Vec3(-std::cos(st.yaw), -std::sin(st.yaw), 0);
      core::Target target;
      target.position = st.avoid_point + away * (2.0 * cfg_->safety.min_separation_m);
      target.position.z() = st.position.z();
      target.yaw = st.yaw;
      lo = core::track_point(target, self, gains_, law_[i], dt);
      law = true;
      break;
    }
    case DroneMode::hover:
      rc.stream = true;
      break;
    default:
      break;
  }
  if (law) {
    rc.a = static_cast<std::int8_t>(lo.rc.a);
    rc.b = static_cast<std::int8_t>(lo.rc.b);
    rc.c = static_cast<std::int8_t>(lo.rc.c);
    rc.d = static_cast<std::int8_t>(lo.rc.d);
    rc.stream = true;
  }
  out.rc[i] = rc;
  out.actions[i] = ActionOut{st.action, st.action_seq};

  const auto& in = inputs_[i];
  DroneView& v = out.views[i];
  v.mode = static_cast<std::uint8_t>(st.mode);
  v.reason = static_cast<std::uint8_t>(st.reason);
  v.link = static_cast<std::uint8_t>(in.link);
  v.flight = static_cast<std::uint8_t>(in.flight);
  v.leader = i == leader_;
  v.retired = st.retired;
  v.pose_ok = st.pose_ok;
  v.mocap_age_s = st.tracked ? st.mocap_age_s : -1.0;
  for (int k = 0; k < 3; ++k) {
    v.position[k] = st.position[k];
    v.setpoint[k] = law ? lo.desired_position[k] : st.position[k];
  }
  v.yaw = st.yaw;
  v.formation_error = law && st.mode == DroneMode::form ? lo.formation_error.norm() : 0.0;
  v.rc[0] = rc.a;
  v.rc[1] = rc.b;
  v.rc[2] = rc.c;
  v.rc[3] = rc.d;
  v.rejected_poses = st.rejected_poses;

  if (LogRecord* r = log(out)) {
    r->type = LogRecord::Type::tick;
    r->drone = static_cast<std::uint16_t>(i);
    r->fleet_state = static_cast<std::uint8_t>(sup_.state());
    r->drone_mode = v.mode;
    r->mocap_valid = st.pose_ok;
    for (int k = 0; k < 3; ++k) {
      r->pos[k] = v.position[k];
      r->setpoint[k] = v.setpoint[k];
    }
    r->yaw = st.yaw;
    r->setpoint_yaw = law ? lo.desired_yaw : st.yaw;
    r->formation_error = v.formation_error;
    for (int k = 0; k < 4; ++k) r->rc[k] = v.rc[k];
  }
}

void ControlStep::step(const Snapshot& s, double t, Outputs& out) noexcept {
  now_ns_ = s.now_ns;
  ++tick_;
  const double dt = stepped_ ? std::clamp(t - last_t_, 0.0, 0.2) : 0.0;
  last_t_ = t;
  stepped_ = true;
  out.n_replies = 0;
  out.n_logs = 0;
  out.dropped_logs = 0;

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
    if (!d.binding.same_as(in.binding)) binding_event(out, i, d.binding);
    in.binding = d.binding;
    out.views[i].battery = d.battery;
    out.views[i].quality = d.quality;
    out.views[i].action = d.action;
  }
  sup_.clear_events();
  sup_.step(inputs_, t);
  for (const OpRequest& r : s.requests) handle(r, t, out);
  const FleetState st = sup_.state();
  if (prev_state_ == FleetState::taking_off && st == FleetState::forming) submit_formup();
  if (st != FleetState::forming && st != FleetState::flying) formup_pending_ = false;
  prev_state_ = st;
  poll_plan(t, out);
  if (formup_active_ && ((st != FleetState::forming && st != FleetState::flying) ||
                         t - switch_start_ >= plan_->total_duration_s)) {
    formup_active_ = false;  // the paths end on the config's slots: cur_slot_ already holds them
    std::fill(plan_index_.begin(), plan_index_.end(), -1);
  }
  if (switch_active_ && sup_.state() != FleetState::switching) {
    for (std::size_t k = 0; k < plan_->n; ++k)
      cur_slot_[static_cast<std::size_t>(plan_->drone[k])] = plan_->path[k].end;
    formation_ = plan_->formation;
    switch_active_ = false;
    std::fill(plan_index_.begin(), plan_index_.end(), -1);
  }
  for (std::size_t i = 0; i < n_; ++i) control(i, t, dt, out);

  char text[104];
  // Once a second each drone's link quality goes to the flight log (events.csv, kind "link"):
  // lost % is over the last `of` commands that expect a reply (tello::LinkQuality).
  if (t - last_link_log_ >= 1.0) {
    last_link_log_ = t;
    for (std::size_t i = 0; i < n_ && i < s.drones.size(); ++i) {
      const tello::LinkQuality& q = s.drones[i].quality;
      std::snprintf(text, sizeof text,
                    "state %.1f/s lost %.1f%% of %u (%llu total) rtt p50 %.1f p99 %.1f ms "
                    "garbage %llu",
                    q.state_hz, q.lost_pct, q.window, static_cast<unsigned long long>(q.lost),
                    q.rtt_p50_ms, q.rtt_p99_ms, static_cast<unsigned long long>(q.garbage));
      event(out, now_ns_, static_cast<int>(i), "link", text);
    }
  }
  for (const auto& e : sup_.events()) {
    const char* name =
        e.drone >= 0 ? cfg_->drones[static_cast<std::size_t>(e.drone)].name.c_str() : "";
    switch (e.kind) {
      case core::SupervisorEvent::Kind::fleet_state:
        std::snprintf(text, sizeof text, "%s -> %s%s%s", core::to_string(e.from_state),
                      core::to_string(e.to_state), e.reason != core::Reason::none ? " " : "",
                      e.reason != core::Reason::none ? core::to_string(e.reason) : "");
        event(out, now_ns_, -1, "state", text);
        break;
      case core::SupervisorEvent::Kind::drone_mode:
        std::snprintf(text, sizeof text, "%s %s (%s)", name, core::to_string(e.mode),
                      core::to_string(e.reason));
        event(out, now_ns_, e.drone, "mode", text);
        break;
      case core::SupervisorEvent::Kind::pose_rejected:
        std::snprintf(text, sizeof text, "%s implausible pose rejected", name);
        event(out, now_ns_, e.drone, "pose_rejected", text);
        break;
      case core::SupervisorEvent::Kind::reseeded:
        std::snprintf(text, sizeof text, "%s track re-seeded", name);
        event(out, now_ns_, e.drone, "reseeded", text);
        break;
    }
  }

  FleetView& f = out.fleet;
  f.state = static_cast<std::uint8_t>(sup_.state());
  set_field(f.formation, cfg_->formations.empty()
                             ? ""
                             : cfg_->formations[static_cast<std::size_t>(formation_)].name);
  set_field(f.trajectory, cfg_->trajectories.empty()
                              ? ""
                              : cfg_->trajectories[static_cast<std::size_t>(trajectory_)].name);
  f.trajectory_time = sup_.trajectory_time();
  std::uint64_t rej = 0;
  for (std::size_t i = 0; i < n_; ++i) rej += sup_.drone(i).rejected_poses;
  f.rejected_poses = rej;
}

// ---- the thread shell -------------------------------------------------------------------

void Histogram::add(std::int64_t ns) noexcept {
  if (ns < 0) ns = 0;
  const auto us = static_cast<std::size_t>(ns / 1000);
  ++bins_[std::min(us, kBins - 1)];
  ++count_;
  max_ns_ = std::max(max_ns_, ns);
}

double Histogram::percentile_us(double p) const noexcept {
  if (count_ == 0) return 0.0;
  const auto want = static_cast<std::uint64_t>(std::ceil(p * static_cast<double>(count_)));
  std::uint64_t acc = 0;
  for (std::size_t b = 0; b < kBins; ++b) {
    acc += bins_[b];
    if (acc >= want) return static_cast<double>(b + 1);
  }
  return static_cast<double>(kBins);
}

namespace {
std::int64_t mono_ns() noexcept {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}
timespec to_timespec(std::int64_t ns) noexcept {
  timespec ts;
  ts.tv_sec = static_cast<time_t>(ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(ns % 1'000'000'000);
  return ts;
}
// One enum since #16 (core/action.hpp, tello uses core::Action): the identity, to be removed.
tello::Action map_action(core::Action a) noexcept {
  return a;
}
}  // namespace

ControlLoop::ControlLoop(ControlStep& step, LoopIo io, const config::LoopConfig& cfg,
                         double mocap_rate_hz)
    : step_(step), io_(io), cfg_(cfg), out_(step.make_outputs()) {
  snap_.assign(step_.size(), DroneSnapshot{});
  ops_.assign(kMaxOpsPerTick, OpRequest{});
  sent_seq_.assign(step_.size(), 0);
  backlog_.assign(16, OpReply{});
  if (!(cfg_.rate_hz > 0.0 && cfg_.rate_hz <= 1000.0))
    throw std::invalid_argument("loop.rate_hz must be in (0, 1000]");
  if (cfg_.align_to_mocap) {
    if (io_.frames == nullptr)
      throw std::invalid_argument("loop.align_to_mocap needs the mocap frame signal");
    if (!(mocap_rate_hz >= cfg_.rate_hz))
      throw std::invalid_argument("loop.align_to_mocap needs mocap.rate_hz >= loop.rate_hz");
    align_half_ns_ = static_cast<std::int64_t>(0.5e9 / mocap_rate_hz);
  }
}

ControlLoop::~ControlLoop() {
  stop();
}

void ControlLoop::start() {
  if (thread_.joinable()) return;
  stop_.store(false);
  go_.store(false);
  thread_ = std::thread([this] { run(); });
  if (cfg_.sched_fifo) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0)
      spdlog::warn("loop: mlockall failed ({}); page faults may delay ticks", std::strerror(errno));
    sched_param sp{};
    sp.sched_priority = cfg_.priority;
    const int rc = pthread_setschedparam(thread_.native_handle(), SCHED_FIFO, &sp);
    if (rc != 0)
      spdlog::warn(
          "loop: SCHED_FIFO priority {} refused ({}); running SCHED_OTHER (grant "
          "CAP_SYS_NICE / LimitRTPRIO)",
          cfg_.priority, std::strerror(rc));
    else
      spdlog::info("loop: SCHED_FIFO priority {}", cfg_.priority);
  }
  if (align_half_ns_ > 0)
    spdlog::info("loop: {} Hz, aligned to mocap frames (window +-{:.1f} ms), {} drones",
                 cfg_.rate_hz, static_cast<double>(align_half_ns_) * 1e-6, step_.size());
  else
    spdlog::info("loop: {} Hz on absolute deadlines, {} drones", cfg_.rate_hz, step_.size());
  go_.store(true, std::memory_order_release);
}

void ControlLoop::stop() {
  stop_.store(true, std::memory_order_release);
  go_.store(true, std::memory_order_release);
  if (thread_.joinable()) thread_.join();
}

std::int64_t ControlLoop::wait_for_tick(std::int64_t next, std::int64_t& late) noexcept {
  if (align_half_ns_ == 0) {
    const timespec dl = to_timespec(next);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &dl, nullptr) == EINTR) {
    }
    const std::int64_t wake = mono_ns();
    late = wake - next;
    return wake;
  }
  // Aligned: the window [next - h, next + h] holds one frame at the mocap rate. Frames that came
  // before it opened belong to the previous tick.
  const timespec open = to_timespec(next - align_half_ns_);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &open, nullptr) == EINTR) {
  }
  const std::uint32_t seen = io_.frames->seq();
  const bool by_frame = io_.frames->wait_newer(seen, next + align_half_ns_);
  const std::int64_t wake = mono_ns();
  if (by_frame) {
    aligned_ticks_.fetch_add(1, std::memory_order_relaxed);
    late = wake - io_.frames->last_rx_ns();
  } else {
    unaligned_ticks_.fetch_add(1, std::memory_order_relaxed);
    late = wake - (next + align_half_ns_);
  }
  return wake;
}

void ControlLoop::run() noexcept {
  prctl(PR_SET_TIMERSLACK, 1000UL, 0, 0, 0);  // 1 us
  while (!go_.load(std::memory_order_acquire)) {
    timespec ts{0, 1'000'000};
    nanosleep(&ts, nullptr);
  }
  const auto period = static_cast<std::int64_t>(1e9 / cfg_.rate_hz);
  std::int64_t next = mono_ns() + period;
  double lat_p99 = 0, comp_p99 = 0;
  const std::size_t n = step_.size();
  while (!stop_.load(std::memory_order_acquire)) {
    std::int64_t late = 0;
    const std::int64_t wake = wait_for_tick(next, late);
    lateness_.add(late);
    if (late > period / 10) ++late_;
    if (const int ms = stall_ms_.exchange(0); ms > 0) {  // debug only: a deliberate stall
      const timespec st = to_timespec(static_cast<std::int64_t>(ms) * 1'000'000);
      nanosleep(&st, nullptr);
    }

    for (std::size_t i = 0; i < n; ++i) {
      DroneSnapshot& d = snap_[i];
      d.pose = io_.poses ? io_.poses->read(i) : mocap::BodySample{};
      d.binding = io_.poses ? io_.poses->read_binding(i) : core::BindingState{};
      if (io_.fleet) {
        const tello::Telemetry tel = io_.fleet->telemetry(i);
        d.link = tel.link;
        d.flight = tel.flight;
        d.battery = tel.battery;
        d.quality = tel.quality;
        d.action = tel.action;
      }
    }
    std::size_t nops = 0;
    while (nops < kMaxOpsPerTick && io_.requests && io_.requests->pop(ops_[nops])) ++nops;
    while (nops < kMaxOpsPerTick && local_in_.pop(ops_[nops])) ++nops;

    Snapshot s;
    s.now_ns = wake;
    s.drones = std::span<const DroneSnapshot>(snap_.data(), n);
    s.requests = std::span<const OpRequest>(ops_.data(), nops);
    step_.step(s, static_cast<double>(wake) * 1e-9, out_);

    if (io_.fleet) {
      for (std::size_t i = 0; i < n; ++i) {
        io_.fleet->set_rc(i, out_.rc[i]);
        const ActionOut& a = out_.actions[i];
        if (a.seq != sent_seq_[i] && a.action != core::Action::none &&
            io_.fleet->request(i, map_action(a.action), a.seq))
          sent_seq_[i] = a.seq;
      }
      io_.fleet->notify();
    }

    auto deliver = [this](const OpReply& r) {
      if (r.id & kLocalBit) return local_out_.push(r);
      return io_.replies != nullptr && io_.replies->push(r);
    };
    std::size_t kept = 0;
    for (std::size_t k = 0; k < n_backlog_; ++k)
      if (!deliver(backlog_[k])) backlog_[kept++] = backlog_[k];
    n_backlog_ = kept;
    for (std::size_t k = 0; k < out_.n_replies; ++k)
      if (!deliver(out_.replies[k])) {
        if (n_backlog_ < backlog_.size())
          backlog_[n_backlog_++] = out_.replies[k];
        else
          ++dropped_replies_;  // a released config in it leaks: the socket is gone or stuck
      }

    dropped_logs_ += out_.dropped_logs;
    if (io_.log)
      for (std::size_t k = 0; k < out_.n_logs; ++k) io_.log->push(out_.logs[k]);

    const std::int64_t done = mono_ns();
    const std::int64_t compute = done - wake;
    compute_.add(compute);
    const bool overrun = done > next + period;
    if (overrun) ++overruns_;
    if (io_.log) {
      LogRecord r;
      r.type = LogRecord::Type::timing;
      r.t_ns = wake;
      r.tick = static_cast<std::uint32_t>(heartbeat_.load(std::memory_order_relaxed) + 1);
      r.lateness_ns = static_cast<std::int32_t>(std::min<std::int64_t>(late, INT32_MAX));
      r.compute_ns = static_cast<std::int32_t>(std::min<std::int64_t>(compute, INT32_MAX));
      r.overrun = overrun;
      io_.log->push(r);
    }
    const std::uint64_t beat = heartbeat_.load(std::memory_order_relaxed) + 1;
    if (beat % 50 == 1) {
      lat_p99 = lateness_.percentile_us(0.99);
      comp_p99 = compute_.percentile_us(0.99);
    }
    if (io_.status) {
      FleetView& f = out_.fleet;
      f.tick = beat;
      f.rate_hz = cfg_.rate_hz;
      f.lateness_p99_us = lat_p99;
      f.compute_p99_us = comp_p99;
      f.lateness_max_us = lateness_.max_us();
      f.overruns = overruns_;
      f.late_wakeups = late_;
      f.dropped_logs = dropped_logs_;
      f.dropped_replies = dropped_replies_;
      for (std::size_t i = 0; i < n; ++i) io_.status->publish(i, out_.views[i]);
      io_.status->publish(f);
    }
    heartbeat_.store(beat, std::memory_order_release);

    next += period;
    const std::int64_t now = mono_ns();
    while (next <= now) next += period;  // missed deadlines are skipped, not caught up
  }
}

}  // namespace skein::daemon
