// A simulated drone for the identification tests, without sockets: one FOPDT plant per law axis
// (core/axis_model.hpp, integrated exactly with core::advance between the delayed command
// changes), x/y in the body frame of the current yaw, and a loop that flies an IdentFlight on
// it with the law holding the drone under test (core::track_point), as ControlStep::control
// does: target(), the law, override(), record(). Measurements may carry noise.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <random>
#include <vector>

#include "skein/core/axis_model.hpp"
#include "skein/core/formation_law.hpp"
#include "skein/core/geometry.hpp"
#include "skein/daemon/ident_flight.hpp"

namespace skein::test {

struct FopdtDrone {
  core::DroneModel model;
  core::Vec3 position = core::Vec3::Zero();
  double yaw = 0.0;
  std::array<core::AxisState, 4> axis{};  // x, y body forward/left; z; yaw (p unused for x, y)
  struct Sent {
    double t;
    std::array<double, 4> u;  // law axis units
  };
  std::vector<Sent> sent;
  double noise = 0.0;  // measurement noise (sd, m; rad for yaw), from a fixed seed
  std::mt19937 rng{7};

  /// The rc sent at time t (u_x = rc b, u_y = -rc a, u_z = rc c, u_yaw = -rc d).
  void send(double t, const core::Rc& rc) {
    sent.push_back({t, {double(rc.b), double(-rc.a), double(rc.c), double(-rc.d)}});
  }

  /// The input acting on axis a at time t: the last command sent at or before t - delay.
  double input(std::size_t a, double t) const {
    const double d = model.axis(core::kAllAxes[a]).delay_s;
    for (auto it = sent.rbegin(); it != sent.rend(); ++it)
      if (it->t + d <= t + 1e-12) return it->u[a];
    return 0.0;
  }

  /// Integrates from t0 to t1, cut where a delayed command takes effect.
  void advance(double t0, double t1) {
    std::vector<double> cuts{t0, t1};
    for (auto it = sent.rbegin(); it != sent.rend() && it->t + 1.0 > t0; ++it)
      for (core::Axis a : core::kAllAxes) {
        const double c = it->t + model.axis(a).delay_s;
        if (c > t0 && c < t1) cuts.push_back(c);
      }
    std::sort(cuts.begin(), cuts.end());
    for (std::size_t k = 0; k + 1 < cuts.size(); ++k) {
      const double a = cuts[k], h = cuts[k + 1] - cuts[k];
      const double x0 = axis[0].p, y0 = axis[1].p, z0 = axis[2].p, w0 = axis[3].p;
      for (std::size_t i = 0; i < 4; ++i)
        core::advance(model.axis(core::kAllAxes[i]), axis[i], input(i, a), h);
      const double dx = axis[0].p - x0, dy = axis[1].p - y0;
      position += core::Vec3(std::cos(yaw) * dx - std::sin(yaw) * dy,
                             std::sin(yaw) * dx + std::cos(yaw) * dy, axis[2].p - z0);
      yaw = core::wrap_angle(yaw + axis[3].p - w0);
    }
  }

  core::DroneStatus status() {
    std::normal_distribution<double> n(0.0, noise);
    core::DroneStatus st;
    st.mode = core::DroneMode::hold;
    st.airborne = st.pose_ok = st.tracked = true;
    st.mocap_age_s = 0.0;
    st.position = position;
    st.yaw = yaw;
    if (noise > 0.0) {
      st.position += core::Vec3(n(rng), n(rng), n(rng));
      st.yaw = core::wrap_angle(yaw + n(rng));
    }
    return st;
  }
};

/// Hold gains for the plants above (P only: a loop gain near 1/s on every axis).
inline core::LawGains hold_gains() {
  core::LawGains g;
  g.xy.kp = 60;
  g.z.kp = 80;
  g.yaw.kp = 60;
  return g;
}

/// Flies `plan` on `drones` (index = the plan's drone) at 50 Hz from t0 until the flight ends
/// and is handed to `sink`; returns the ticks flown. Drones not under test get no rc.
inline int fly_identification(daemon::IdentFlight& flight, const core::IdentPlan& plan,
                              std::vector<FopdtDrone>& drones, daemon::IdentSink* sink,
                              double t0 = 100.0) {
  const double dt = 0.02;
  const core::LawGains gains = hold_gains();
  std::vector<core::LawState> law(drones.size());
  const char* why = "";
  if (!flight.begin(plan, t0, &why)) return -1;
  for (int k = 0;; ++k) {
    const double t = t0 + dt * k;
    if (flight.advance(t, sink)) return k;
    for (std::size_t i = 0; i < drones.size(); ++i) {
      tello::RcCommand rc;
      if (flight.testing(i)) {
        const core::DroneStatus st = drones[i].status();
        const core::Target target = flight.target(st, nullptr);
        const core::Pose self{st.position, core::quat_from_yaw(st.yaw), st.yaw};
        const core::LawOutput out = core::track_point(target, self, gains, law[i], dt);
        rc.a = out.rc.a;
        rc.b = out.rc.b;
        rc.c = out.rc.c;
        rc.d = out.rc.d;
        flight.override(rc, law[i]);
        flight.record(st, t, rc);
      }
      drones[i].send(t, rc);
    }
    for (auto& d : drones) d.advance(t, t + dt);
  }
}

}  // namespace skein::test
