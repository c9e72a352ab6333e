// The paper's planar leader-follower model, eq. 1-6. Pure functions on small structs; every
// function here is cheap, allocation-free and control-loop safe.
//
//   eq. 1  [x_dot; y_dot; psi_dot] = [R(psi) 0; 0 1] [v_x; v_y; omega]   (body velocity -> world)
//   eq. 2  l_x = -(x_L - x_F) cos psi_L - (y_L - y_F) sin psi_L
//          l_y =  (x_L - x_F) sin psi_L - (y_L - y_F) cos psi_L
//          i.e. l = R(psi_L)^T (p_F - p_L): the follower's position in the leader frame
//          (x forward, y left).
//   eq. 3  l_x = l cos psi, l_y = l sin psi       (psi here: the bearing of the follower)
//   eq. 4  l_dot = [l_y w_L; -l_x w_L] + R(e_psi) v_F - v_L,   e_psi = psi_F - psi_L
//   eq. 5  e = l^d - l
//   eq. 6  e_dot = [(-l^d_y + e_y) w_L + v_Lx; (l^d_x - e_x) w_L + v_Ly; -w_L]
//                  + [-cos e_psi, sin e_psi, 0; -sin e_psi, -cos e_psi, 0; 0, 0, 1] [v_F; w_F]
//
// Sign check (verified, and pinned by the finite-difference tests): differentiating eq. 2 with
// eq. 1 gives exactly eq. 4 as printed, and differentiating eq. 5 (l^d constant) with l = l^d - e
// gives exactly eq. 6 as printed, including e_psi_dot = w_F - w_L. No discrepancy was found.
#pragma once

#include "skein/core/geometry.hpp"

namespace skein::core {

/// A vehicle in the plane: world position, yaw, and body-frame velocities (v_x forward,
/// v_y left) and yaw rate, as eq. 1 uses them.
struct PlanarState {
  double x = 0.0;
  double y = 0.0;
  double psi = 0.0;
  double vx = 0.0;
  double vy = 0.0;
  double omega = 0.0;
};

/// World-frame rates of eq. 1.
struct PlanarRates {
  double x_dot = 0.0;
  double y_dot = 0.0;
  double psi_dot = 0.0;
};

/// eq. 3's polar form of a separation: distance l and bearing psi (rad).
struct Polar {
  double l = 0.0;
  double psi = 0.0;
};

/// eq. 6's error rates.
struct ErrorRates {
  double ex_dot = 0.0;
  double ey_dot = 0.0;
  double epsi_dot = 0.0;
};

/// eq. 1. Control-loop safe.
PlanarRates kinematics(const PlanarState& s) noexcept;

/// Exact integration of eq. 1 over dt with constant body velocity and yaw rate (the arc).
/// Control-loop safe.
PlanarState advance(const PlanarState& s, double dt) noexcept;

/// eq. 2: the follower's position in the leader frame. Control-loop safe.
Vec2 separation(const PlanarState& leader, const PlanarState& follower) noexcept;

/// eq. 3, both ways. Control-loop safe.
Polar to_polar(const Vec2& l) noexcept;
Vec2 from_polar(const Polar& p) noexcept;

/// eq. 4: the time derivative of eq. 2. Control-loop safe.
Vec2 separation_rate(const PlanarState& leader, const PlanarState& follower) noexcept;

/// eq. 5: the formation error e = l^d - l. Control-loop safe.
Vec2 formation_error(const Vec2& desired, const Vec2& actual) noexcept;

/// eq. 6: rates of (e_x, e_y, e_psi) for a constant desired separation l^d. Control-loop safe.
ErrorRates formation_error_rate(const Vec2& desired, const PlanarState& leader,
                                const PlanarState& follower) noexcept;

}  // namespace skein::core
