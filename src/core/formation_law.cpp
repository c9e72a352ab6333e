#include "skein/core/formation_law.hpp"

#include <algorithm>
#include <cmath>

#include "skein/core/frames.hpp"
#include "skein/core/leader_follower.hpp"

namespace skein::core {
namespace {

bool finite(const Vec3& v) noexcept {
  return v.allFinite();
}
bool finite(const Pose& p) noexcept {
  return finite(p.position) && std::isfinite(p.yaw);
}

// The shared PID path: target -> body error (eq. 9) -> PIDs -> rc.
LawOutput drive(const Target& t, const Pose& self, const LawGains& g, LawState& st,
                double dt) noexcept {
  LawOutput out;
  out.desired_position = t.position;
  out.desired_yaw = wrap_angle(t.yaw);
  if (!finite(self) || !finite(t.position) || !std::isfinite(t.yaw) || !std::isfinite(dt) ||
      dt <= 0.0) {
    return out;  // rc stays 0 0 0 0, states untouched
  }
  const Vec2 e_xy = body_frame_error(t.position.head<2>(), self.position.head<2>(), self.yaw);
  out.body_error = Vec3(e_xy.x(), e_xy.y(), t.position.z() - self.position.z());
  out.yaw_error = wrap_angle(out.desired_yaw - self.yaw);

  double ux = pid_update(g.xy, st.x, out.body_error.x(), dt);
  double uy = pid_update(g.xy, st.y, out.body_error.y(), dt);
  double uz = pid_update(g.z, st.z, out.body_error.z(), dt);
  double uyaw = pid_update(g.yaw, st.yaw, out.yaw_error, dt);

  if (g.leader_feedforward && finite(t.velocity) && finite(t.acceleration) &&
      std::isfinite(t.yaw_rate)) {
    const Vec3 vb = world_to_body(t.velocity, self.yaw);
    const Vec3 ab = world_to_body(t.acceleration, self.yaw);
    const DroneModel& m = g.model;
    ux += inverse_gain(m.x, vb.x() + m.x.tau_s * ab.x());
    uy += inverse_gain(m.y, vb.y() + m.y.tau_s * ab.y());
    uz += inverse_gain(m.z, vb.z() + m.z.tau_s * ab.z());
    uyaw += inverse_gain(m.yaw, t.yaw_rate);
  }
  out.rc = Rc{to_rc(-uy), to_rc(ux), to_rc(uz), to_rc(-uyaw)};
  return out;
}

}  // namespace

int to_rc(double u) noexcept {
  if (!std::isfinite(u)) return 0;
  return static_cast<int>(std::lround(std::clamp(u, -100.0, 100.0)));
}

LawOutput follow(const Pose& leader, const LeaderMotion* motion, const Pose& follower,
                 const Slot& slot, const LawGains& gains, LawState& state, double dt) noexcept {
  Target t;
  const Vec2 offset_world = body_to_world(Vec2(slot.lx, slot.ly), leader.yaw);  // R(psi_L) l^d
  t.position = Vec3(leader.position.x() + offset_world.x(), leader.position.y() + offset_world.y(),
                    leader.position.z() + slot.dz);
  t.yaw = leader.yaw + slot.dyaw;
  if (motion != nullptr) {
    // Velocity of the slot point: v_L + w_L x (R l^d); acceleration a_L - w_L^2 R l^d.
    const double w = motion->yaw_rate;
    const Vec2 slot_rate =
        body_to_world(Vec2(motion->slot_velocity.x(), motion->slot_velocity.y()), leader.yaw);
    t.velocity = motion->velocity + Vec3(-w * offset_world.y(), w * offset_world.x(), 0) +
                 Vec3(slot_rate.x(), slot_rate.y(), motion->slot_velocity.z());
    t.acceleration = motion->acceleration - Vec3(offset_world.x(), offset_world.y(), 0) * (w * w);
    t.yaw_rate = motion->yaw_rate;
  }
  LawOutput out = drive(t, follower, gains, state, dt);
  if (finite(leader) && finite(follower)) {
    PlanarState L, F;
    L.x = leader.position.x();
    L.y = leader.position.y();
    L.psi = leader.yaw;
    F.x = follower.position.x();
    F.y = follower.position.y();
    F.psi = follower.yaw;
    out.formation_error = formation_error(Vec2(slot.lx, slot.ly), separation(L, F));  // eq. 5, 2
  }
  return out;
}

LawOutput track_point(const Target& target, const Pose& self, const LawGains& gains,
                      LawState& state, double dt) noexcept {
  return drive(target, self, gains, state, dt);
}

}  // namespace skein::core
