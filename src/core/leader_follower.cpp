#include "skein/core/leader_follower.hpp"

#include <cmath>

#include "skein/core/frames.hpp"

namespace skein::core {

PlanarRates kinematics(const PlanarState& s) noexcept {
  const Vec2 v = body_to_world(Vec2(s.vx, s.vy), s.psi);  // eq. 1
  return PlanarRates{v.x(), v.y(), s.omega};
}

PlanarState advance(const PlanarState& s, double dt) noexcept {
  PlanarState out = s;
  const double dpsi = s.omega * dt;
  // Body velocity rotated by the mean heading over the step, scaled by sin(x)/x for the arc.
  const double half = 0.5 * dpsi;
  const double k = std::abs(half) < 1e-9 ? 1.0 - half * half / 6.0 : std::sin(half) / half;
  const Vec2 d = body_to_world(Vec2(s.vx, s.vy), s.psi + half) * (k * dt);
  out.x += d.x();
  out.y += d.y();
  out.psi = s.psi + dpsi;
  return out;
}

Vec2 separation(const PlanarState& L, const PlanarState& F) noexcept {
  const double c = std::cos(L.psi), s = std::sin(L.psi);
  const double dx = L.x - F.x, dy = L.y - F.y;
  return Vec2(-dx * c - dy * s,  // eq. 2, l_x
              dx * s - dy * c);  // eq. 2, l_y
}

Polar to_polar(const Vec2& l) noexcept {
  return Polar{l.norm(), std::atan2(l.y(), l.x())};
}

Vec2 from_polar(const Polar& p) noexcept {
  return Vec2(p.l * std::cos(p.psi), p.l * std::sin(p.psi));  // eq. 3
}

Vec2 separation_rate(const PlanarState& L, const PlanarState& F) noexcept {
  const Vec2 l = separation(L, F);
  const double e_psi = F.psi - L.psi;
  const Vec2 vf = body_to_world(Vec2(F.vx, F.vy), e_psi);  // R(e_psi) v_F
  return Vec2(l.y() * L.omega + vf.x() - L.vx,             // eq. 4
              -l.x() * L.omega + vf.y() - L.vy);
}

Vec2 formation_error(const Vec2& desired, const Vec2& actual) noexcept {
  return desired - actual;  // eq. 5
}

ErrorRates formation_error_rate(const Vec2& ld, const PlanarState& L,
                                const PlanarState& F) noexcept {
  const Vec2 e = formation_error(ld, separation(L, F));
  const double e_psi = F.psi - L.psi;
  const double c = std::cos(e_psi), s = std::sin(e_psi);
  ErrorRates r;
  r.ex_dot = (-ld.y() + e.y()) * L.omega + L.vx - c * F.vx + s * F.vy;  // eq. 6
  r.ey_dot = (ld.x() - e.x()) * L.omega + L.vy - s * F.vx - c * F.vy;
  r.epsi_dot = -L.omega + F.omega;
  return r;
}

}  // namespace skein::core
