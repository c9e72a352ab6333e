#include "skein/sim/world.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace skein::sim {

namespace {

int clamp_rc(int v) noexcept {
  return std::clamp(v, -100, 100);
}

bool airborne(Motor m) noexcept {
  return m == Motor::taking_off || m == Motor::flying || m == Motor::moving ||
         m == Motor::landing || m == Motor::falling;
}

core::Vec2 forward_of(double yaw) noexcept {
  return {std::cos(yaw), std::sin(yaw)};
}
core::Vec2 right_of(double yaw) noexcept {
  return {std::sin(yaw), -std::cos(yaw)};
}

}  // namespace

const char* motor_name(Motor m) noexcept {
  switch (m) {
    case Motor::landed:
      return "landed";
    case Motor::taking_off:
      return "taking_off";
    case Motor::flying:
      return "flying";
    case Motor::moving:
      return "moving";
    case Motor::landing:
      return "landing";
    case Motor::falling:
      return "falling";
  }
  return "unknown";
}

World::World(std::size_t n, const Dynamics& dyn, const std::vector<core::Vec3>& start,
             std::vector<Dynamics> per_body)
    : dyn_(dyn), per_body_(std::move(per_body)), bodies_(n), near_(n) {
  if (!per_body_.empty() && per_body_.size() != n)
    throw std::invalid_argument("World: per-body dynamics for " + std::to_string(per_body_.size()) +
                                " bodies, the world has " + std::to_string(n));
  for (std::size_t i = 0; i < n && i < start.size(); ++i) {
    bodies_[i].pos = start[i];
    bodies_[i].pos.z() = std::max(0.0, start[i].z());
  }
}

void World::set_rc(std::size_t i, const Rc& rc, double now) noexcept {
  if (i >= bodies_.size()) return;
  Body& b = bodies_[i];
  Rc c{clamp_rc(rc.a), clamp_rc(rc.b), clamp_rc(rc.c), clamp_rc(rc.d)};
  if (b.rc_count == Body::kDelaySlots) {  // full: the oldest takes effect now
    b.rc = b.rc_queue[b.rc_head];
    b.rc_head = (b.rc_head + 1) % Body::kDelaySlots;
    --b.rc_count;
  }
  const std::size_t tail = (b.rc_head + b.rc_count) % Body::kDelaySlots;
  b.rc_due[tail] = now + dynamics(i).delay_s;
  b.rc_queue[tail] = c;
  ++b.rc_count;
}

bool World::takeoff(std::size_t i) noexcept {
  if (i >= bodies_.size() || bodies_[i].motor != Motor::landed) return false;
  Body& b = bodies_[i];
  b.motor = Motor::taking_off;
  b.phase_t = 0.0;
  b.rc = {};
  b.rc_count = 0;
  return true;
}

bool World::land(std::size_t i) noexcept {
  if (i >= bodies_.size()) return false;
  Body& b = bodies_[i];
  if (!airborne(b.motor) || b.motor == Motor::falling) return false;
  b.motor = Motor::landing;
  b.phase_t = 0.0;
  return true;
}

void World::emergency(std::size_t i) noexcept {
  if (i >= bodies_.size()) return;
  Body& b = bodies_[i];
  if (b.motor == Motor::landed) return;
  b.motor = b.pos.z() > 0.0 ? Motor::falling : Motor::landed;
  if (b.motor == Motor::landed) reset_landed(i);
}

void World::stop(std::size_t i) noexcept {
  if (i >= bodies_.size()) return;
  Body& b = bodies_[i];
  b.rc = {};
  b.rc_count = 0;
  if (b.motor == Motor::moving) b.motor = Motor::flying;
}

bool World::move(std::size_t i, const core::Vec3& d, double turn_cw, double speed) noexcept {
  if (i >= bodies_.size() || bodies_[i].motor != Motor::flying || speed <= 0.0) return false;
  Body& b = bodies_[i];
  const core::Vec2 f = forward_of(b.yaw), r = right_of(b.yaw);
  b.move_target =
      b.pos + core::Vec3(f.x() * d.x() + r.x() * d.y(), f.y() * d.x() + r.y() * d.y(), d.z());
  b.move_target.z() = std::max(0.2, b.move_target.z());  // the drone will not fly into the floor
  b.move_yaw_left = -turn_cw;
  b.move_speed = speed;
  b.rc = {};
  b.rc_count = 0;
  b.motor = Motor::moving;
  return true;
}

void World::gust(std::size_t i, const core::Vec3& acc, double duration, double now) noexcept {
  if (i >= bodies_.size()) return;
  bodies_[i].gust = acc;
  bodies_[i].gust_until = now + std::max(0.0, duration);
}

bool World::place(std::size_t i, const core::Vec3& pos, double yaw) noexcept {
  if (i >= bodies_.size() || bodies_[i].motor != Motor::landed) return false;
  Body& b = bodies_[i];
  b.pos = pos;
  b.ground_z = pos.z();
  b.yaw = core::wrap_angle(yaw);
  return true;
}

void World::reset_landed(std::size_t i) noexcept {
  if (i >= bodies_.size()) return;
  Body& b = bodies_[i];
  b.pos.z() = b.ground_z;
  b.vel.setZero();
  b.acc.setZero();
  b.yaw_rate = 0.0;
  b.motor = Motor::landed;
  b.rc = {};
  b.rc_count = 0;
  b.phase_t = 0.0;
}

// The grid is filed at the step's start and bodies move while the step goes through them: its
// cells are wider than the radius by more than any body moves in one step (5 m/s at the slowest
// physics rate, 10 Hz), so every body within the radius is still among the candidates.
constexpr double kDownwashCellMargin = 0.5;

double World::downwash(std::size_t i) const noexcept {
  const Body& b = bodies_[i];
  double worst = 0.0;
  const double r = dyn_.downwash_radius_m;
  if (r <= 0.0) return 0.0;
  near_.near(b.pos, [&](std::size_t j) {
    if (j == i) return;
    const Body& o = bodies_[j];
    if (o.motor == Motor::landed || o.motor == Motor::falling) return;
    const double dz = o.pos.z() - b.pos.z();
    if (dz <= 0.0 || dz > dyn_.downwash_height_m) return;
    const double dx = o.pos.x() - b.pos.x(), dy = o.pos.y() - b.pos.y();
    const double h = std::sqrt(dx * dx + dy * dy);
    if (h < r) worst = std::max(worst, dyn_.downwash_acc * (1.0 - h / r));
  });
  return worst;
}

void World::step(double dt, double now) noexcept {
  if (dt <= 0.0) return;
  if (dyn_.downwash_radius_m > 0.0)
    near_.build(
        bodies_.size(), dyn_.downwash_radius_m + kDownwashCellMargin,
        [this](std::size_t j) -> const core::Vec3& { return bodies_[j].pos; },
        [](std::size_t) { return true; });
  for (std::size_t i = 0; i < bodies_.size(); ++i) step_body(i, dt, now);
}

void World::step_body(std::size_t i, double dt, double now) noexcept {
  Body& b = bodies_[i];
  const Dynamics& dyn = dynamics(i);
  // rc that has cleared the transport delay comes into effect (latched).
  while (b.rc_count > 0 && b.rc_due[b.rc_head] <= now + 1e-9) {
    b.rc = b.rc_queue[b.rc_head];
    b.rc_head = (b.rc_head + 1) % Body::kDelaySlots;
    --b.rc_count;
  }
  if (b.motor == Motor::landed) {
    b.vel.setZero();
    b.acc.setZero();
    b.yaw_rate = 0.0;
    b.pos.z() = b.ground_z;
    return;
  }
  const core::Vec3 v0 = b.vel;
  if (b.motor != Motor::falling) b.motor_time_s += dt;
  b.phase_t += dt;
  switch (b.motor) {
    case Motor::landed:
      break;
    case Motor::taking_off: {
      b.vel = core::Vec3::Zero();
      if (b.phase_t > dyn.takeoff_spinup_s) {
        b.vel.z() = dyn.takeoff_climb_mps;
        b.pos.z() += dyn.takeoff_climb_mps * dt;
        if (b.pos.z() >= b.ground_z + dyn.takeoff_alt_m) {
          b.pos.z() = b.ground_z + dyn.takeoff_alt_m;
          b.vel.setZero();
          b.motor = Motor::flying;
        }
      }
      break;
    }
    case Motor::landing: {
      b.vel = core::Vec3(0, 0, -dyn.land_mps);
      b.pos.z() -= dyn.land_mps * dt;
      if (b.pos.z() <= 0.0) {
        b.ground_z = 0.0;
        reset_landed(i);
        return;
      }
      break;
    }
    case Motor::falling: {
      b.vel.z() -= dyn.gravity * dt;
      b.pos += b.vel * dt;
      if (b.pos.z() <= 0.0) {
        b.ground_z = 0.0;
        reset_landed(i);
        return;
      }
      break;
    }
    case Motor::moving: {
      const core::Vec3 d = b.move_target - b.pos;
      const double dist = d.norm(), stepm = b.move_speed * dt;
      if (dist > stepm) {
        b.vel = d / dist * b.move_speed;
        b.pos += b.vel * dt;
      } else {
        b.pos = b.move_target;
        b.vel.setZero();
        const double turn = dyn.full_stick_yaw_rps * dt;
        if (std::abs(b.move_yaw_left) > turn) {
          const double s = b.move_yaw_left > 0 ? turn : -turn;
          b.yaw = core::wrap_angle(b.yaw + s);
          b.move_yaw_left -= s;
          b.yaw_rate = s / dt;
        } else {
          b.yaw = core::wrap_angle(b.yaw + b.move_yaw_left);
          b.move_yaw_left = 0.0;
          b.yaw_rate = 0.0;
          b.motor = Motor::flying;
        }
      }
      break;
    }
    case Motor::flying: {
      // Body-frame sticks -> desired world velocity; first-order response with limits.
      const core::Vec2 f = forward_of(b.yaw), r = right_of(b.yaw);
      const double k_lat = lateral_full_stick_mps(dyn), tau_lat = lateral_tau_s(dyn);
      const double vf = dyn.full_stick_xy_mps * b.rc.b / 100.0;
      const double vr = k_lat * b.rc.a / 100.0;
      core::Vec2 axy;
      if (k_lat == dyn.full_stick_xy_mps && tau_lat == dyn.tau_xy_s) {
        const core::Vec2 vdes = f * vf + r * vr;
        axy = (vdes - b.vel.head<2>()) / dyn.tau_xy_s;
      } else {  // per body axis: forward and lateral each with its own gain and tau
        const core::Vec2 v = b.vel.head<2>();
        axy = f * ((vf - v.dot(f)) / dyn.tau_xy_s) + r * ((vr - v.dot(r)) / tau_lat);
      }
      const double an = axy.norm();
      if (an > dyn.max_acc_xy) axy *= dyn.max_acc_xy / an;
      double az = (dyn.full_stick_z_mps * b.rc.c / 100.0 - b.vel.z()) / dyn.tau_z_s;
      az = std::clamp(az, -dyn.max_acc_z, dyn.max_acc_z);
      core::Vec3 a(axy.x(), axy.y(), az);
      if (now <= b.gust_until) a += b.gust;
      a.z() -= downwash(i);
      b.vel += a * dt;
      b.pos += b.vel * dt;
      const double rate_des = -dyn.full_stick_yaw_rps * b.rc.d / 100.0;  // d>0: clockwise
      b.yaw_rate += (rate_des - b.yaw_rate) / dyn.tau_yaw_s * dt;
      b.yaw = core::wrap_angle(b.yaw + b.yaw_rate * dt);
      if (b.pos.z() < 0.0) {  // ground contact while flying
        b.pos.z() = 0.0;
        b.vel.z() = std::max(0.0, b.vel.z());
      }
      break;
    }
  }
  b.acc = (b.vel - v0) / dt;
}

void World::tilt(std::size_t i, double& pitch, double& roll) const noexcept {
  pitch = roll = 0.0;
  if (i >= bodies_.size()) return;
  const Body& b = bodies_[i];
  if (b.motor == Motor::landed || b.motor == Motor::falling) return;
  const core::Vec2 f = forward_of(b.yaw), r = right_of(b.yaw);
  const core::Vec2 a = b.acc.head<2>();
  pitch = -std::atan(a.dot(f) / dyn_.gravity);  // nose down to accelerate forward
  roll = std::atan(a.dot(r) / dyn_.gravity);    // right wing down to accelerate right
}

core::Quat World::orientation(std::size_t i) const noexcept {
  if (i >= bodies_.size()) return core::Quat::Identity();
  double pitch = 0, roll = 0;
  tilt(i, pitch, roll);
  // Z-up world, body x forward / y left / z up: nose-down is +rotation about body y.
  const core::Quat q = core::Quat(Eigen::AngleAxisd(bodies_[i].yaw, core::Vec3::UnitZ())) *
                       core::Quat(Eigen::AngleAxisd(-pitch, core::Vec3::UnitY())) *
                       core::Quat(Eigen::AngleAxisd(roll, core::Vec3::UnitX()));
  return q.normalized();
}

}  // namespace skein::sim
