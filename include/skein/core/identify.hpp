// System identification of one axis (core/axis_model.hpp's FOPDT model) from a flight record:
// the rc commands sent and the positions measured along the axis.
//
// The model's position is linear in the gains once tau and d are fixed: with the commands split
// into their positive part u+ and negative part u-, and y_tau,d[w] the model's position response
// to the input w with unit gain from rest,
//   p(t) = p0 + v0 tau (1 - e^{-(t - t0)/tau}) + k y_tau,d[u+](t) + k_neg y_tau,d[u-](t)
// (v0: the velocity at the first measurement t0, decaying with the lag). The fit is a separable
// least squares (variable projection, Golub & Pereyra 1973): for each (tau, d) on a grid, the
// linear parameters (p0, v0, k, k_neg) by linear least squares, and the (tau, d) of the least
// residual, refined on successively finer grids around it (windows of +-2 steps, each step a
// quarter of the last, re-centred while the best sits on a window's inner edge) down to steps of
// at most 1 ms in d and 1 % in tau, then polished by Levenberg-Marquardt steps (Marquardt 1963)
// over all the parameters, J by central differences: tau and d trade against each other along a
// narrow valley that a grid samples unevenly (a grid alone misses its floor by ~0.3 % in tau).
// The responses are integrated exactly with advance(), segment by segment between the delayed
// command changes and the measurement times. With one gain (asymmetric off, or the commands of
// one sign only) the u+ and u- columns are one, y[u], and k_neg is 0.
// Uncertainties are the square roots of the diagonal of sigma^2 (J^T J)^-1 at the optimum (J: the
// Jacobian of the model's positions in all six parameters, five with one gain, by central
// differences; sigma^2 = SSE / (n - parameters)), i.e. the usual linearised standard errors,
// which assume white measurement noise (infinite when J^T J is singular).
//
// Pure and deterministic. Allocates (it is given whole records): never in the control loop.
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "skein/core/axis_model.hpp"

namespace skein::core {

/// One command as sent: u (the law's axis units, see axis_model.hpp) from time t until the next.
struct CommandSample {
  double t = 0.0;
  double u = 0.0;
};

/// One measurement: the position along the axis (m, or unwrapped rad for yaw) at time t.
struct PositionSample {
  double t = 0.0;
  double p = 0.0;
};

struct FitOptions {
  double tau_min_s = 0.05, tau_max_s = 1.5;     // search range of tau
  double delay_min_s = 0.0, delay_max_s = 0.4;  // search range of d
  bool asymmetric = true;        // fit k_neg apart from k (needs both signs in the commands)
  std::size_t min_samples = 20;  // fewer measurements than this: not ok
};

struct AxisFit {
  bool ok = false;
  std::string error;  // why not ok ("too few samples", "no positive commands", ...)
  AxisModel model;    // k, k_neg (0 when asymmetric is off or u never went negative), tau, d
  double k_sd = 0.0, k_neg_sd = 0.0, tau_sd = 0.0, delay_sd = 0.0;  // standard errors
  double rms_m = 0.0;  // residual RMS (the axis's units)
  std::size_t samples = 0;
  // The fitted model's positions at the measurement times (with the fitted p0 and v0), for a
  // plot of the fit against the measurement; empty when not ok.
  std::vector<double> model_p;
};

/// Fits the axis from the commands (sorted by t; the first must be at or before the first
/// measurement minus the largest delay searched, else the earlier input is taken as 0) and the
/// measurements (sorted by t). Not control-loop safe.
AxisFit fit_axis(std::span<const CommandSample> commands, std::span<const PositionSample> positions,
                 const FitOptions& options = {});

}  // namespace skein::core
