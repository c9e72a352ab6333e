// Plants for the paper's numerical PID experiment (Fig. 8/9). The paper gives no plant, so these
// are chosen and documented here. Every plant saturates its input: |u| <= u_max before it acts.
//
//   lag_integrator (default; a Tello axis: stick -> first-order velocity -> position)
//        v' = (gain * u - v) / tau,   y' = v
//   first_order    (a lag with DC gain: y settles at gain * u)
//        y' = (gain * u - y) / tau
//   integrator     (pure integrator)
//        y' = gain * u
//
// The lags are integrated exactly for a piecewise-constant u (zero-order hold), the positions by
// the trapezoid rule over the velocity, so dt = 1 ms is accurate.
#pragma once

#include <optional>
#include <span>
#include <string_view>

namespace skein::pidlab {

enum class PlantKind { lag_integrator, first_order, integrator };

struct Plant {
  PlantKind kind = PlantKind::lag_integrator;
  double gain = 100.0;   // lag_integrator/integrator: (units/s) per u; first_order: units per u
  double tau_s = 0.05;   // lag time constant (unused by integrator)
  double u_max = 100.0;  // actuator saturation
};

struct PlantState {
  double y = 0.0;  // output
  double v = 0.0;  // velocity (lag_integrator only)
};

/// "lag_integrator", "first_order", "integrator".
std::string_view to_string(PlantKind k) noexcept;
std::optional<PlantKind> plant_kind_from_string(std::string_view name) noexcept;
inline constexpr PlantKind kAllPlants[] = {PlantKind::lag_integrator, PlantKind::first_order,
                                           PlantKind::integrator};

/// The documented default parameters of each plant (u_max 100 for all):
///   lag_integrator: gain 100 (units/s)/u, tau 0.05 s  (full stick: 10000 units/s)
///   first_order:    gain 20 units/u,     tau 0.50 s   (full stick: settles at 2000 units)
///   integrator:     gain 30 (units/s)/u
Plant default_plant(PlantKind k) noexcept;

/// One line describing the plant law and its parameters (for --help and tables).
std::string_view describe(PlantKind k) noexcept;

/// Advances the plant by dt with input u (saturated to +-u_max first); returns the new output.
/// Pure, no allocation.
double plant_step(const Plant& p, PlantState& s, double u, double dt) noexcept;

}  // namespace skein::pidlab
