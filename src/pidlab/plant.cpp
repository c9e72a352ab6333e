#include "skein/pidlab/plant.hpp"

#include <algorithm>
#include <cmath>

namespace skein::pidlab {

std::string_view to_string(PlantKind k) noexcept {
  switch (k) {
    case PlantKind::lag_integrator:
      return "lag_integrator";
    case PlantKind::first_order:
      return "first_order";
    case PlantKind::integrator:
      return "integrator";
  }
  return "unknown";
}

std::optional<PlantKind> plant_kind_from_string(std::string_view name) noexcept {
  for (PlantKind k : kAllPlants) {
    if (to_string(k) == name) return k;
  }
  return std::nullopt;
}

Plant default_plant(PlantKind k) noexcept {
  switch (k) {
    case PlantKind::lag_integrator:
      return Plant{k, 100.0, 0.05, 100.0};
    case PlantKind::first_order:
      return Plant{k, 20.0, 0.50, 100.0};
    case PlantKind::integrator:
      return Plant{k, 30.0, 0.0, 100.0};
  }
  return Plant{};
}

std::string_view describe(PlantKind k) noexcept {
  switch (k) {
    case PlantKind::lag_integrator:
      return "lag_integrator: v' = (gain*u - v)/tau, y' = v (Tello axis: stick -> velocity -> "
             "position); default gain 100 (units/s)/u, tau 0.05 s";
    case PlantKind::first_order:
      return "first_order: y' = (gain*u - y)/tau; default gain 20 units/u, tau 0.5 s";
    case PlantKind::integrator:
      return "integrator: y' = gain*u; default gain 30 (units/s)/u";
  }
  return "unknown";
}

double plant_step(const Plant& p, PlantState& s, double u, double dt) noexcept {
  const double lim = (p.u_max > 0.0) ? p.u_max : 0.0;
  u = std::clamp(u, -lim, lim);
  if (!(dt > 0.0)) return s.y;
  // Exact zero-order-hold step of x' = (target - x)/tau; tau <= 0 means x jumps to target.
  auto lag = [dt](double x, double target, double tau) {
    if (!(tau > 0.0)) return target;
    return target + (x - target) * std::exp(-dt / tau);
  };
  switch (p.kind) {
    case PlantKind::lag_integrator: {
      const double v0 = s.v;
      s.v = lag(s.v, p.gain * u, p.tau_s);
      s.y += 0.5 * (v0 + s.v) * dt;
      break;
    }
    case PlantKind::first_order:
      s.y = lag(s.y, p.gain * u, p.tau_s);
      break;
    case PlantKind::integrator:
      s.y += p.gain * u * dt;
      break;
  }
  return s.y;
}

}  // namespace skein::pidlab
