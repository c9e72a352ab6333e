// The identification fit (see identify.hpp): separable least squares over (tau, d), zooming grids.
#include "skein/core/identify.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace skein::core {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The validated record: the command change points (earlier input 0), the measurement times and
// positions, and whether the fit has two gains.
struct Record {
  std::vector<CommandSample> changes;
  std::vector<double> t;
  Eigen::VectorXd y;
  bool two_gains = false;
  Eigen::Index cols() const { return two_gains ? 4 : 3; }
};

// The regressor columns at (tau, d), one row per measurement: 1 (p0), tau (1 - e^{-(t-t0)/tau})
// (v0), y[u+] and y[u-] (two gains) or y[u] (one gain), each from rest at t0, by advance() over
// the segments between the delayed command changes and the measurement times.
void regressors(const Record& r, double tau, double d, Eigen::MatrixXd& a) {
  const AxisModel unit{1.0, 0.0, tau, d};
  AxisState pos, neg, drift{0.0, 1.0};
  std::size_t j = 0;
  double u = 0.0;
  const double t0 = r.t.front();
  while (j < r.changes.size() && r.changes[j].t + d <= t0) u = r.changes[j++].u;
  double now = t0;
  auto step = [&](double until) {
    const double h = until - now;
    if (r.two_gains) {
      advance(unit, pos, std::max(u, 0.0), h);
      advance(unit, neg, std::min(u, 0.0), h);
    } else {
      advance(unit, pos, u, h);
    }
    advance(unit, drift, 0.0, h);
    now = until;
  };
  for (std::size_t i = 0; i < r.t.size(); ++i) {
    while (j < r.changes.size() && r.changes[j].t + d <= r.t[i]) {
      step(r.changes[j].t + d);
      u = r.changes[j++].u;
    }
    step(r.t[i]);
    const auto row = static_cast<Eigen::Index>(i);
    a(row, 0) = 1.0;
    a(row, 1) = drift.p;
    a(row, 2) = pos.p;
    if (r.two_gains) a(row, 3) = neg.p;
  }
}

// Solves the symmetric positive (semi)definite m x = b after scaling m to a unit diagonal; false
// when m is singular (a zero diagonal or a pivot below 1e-12 of the largest).
bool solve_scaled(const Eigen::MatrixXd& m, const Eigen::MatrixXd& b, Eigen::MatrixXd& x) {
  const Eigen::VectorXd diag = m.diagonal();
  if (!(diag.minCoeff() > 0.0) || !diag.allFinite()) return false;
  const Eigen::VectorXd s = diag.cwiseSqrt().cwiseInverse();
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(s.asDiagonal() * m * s.asDiagonal());
  if (ldlt.info() != Eigen::Success) return false;
  const Eigen::VectorXd pivots = ldlt.vectorD();
  if (!(pivots.minCoeff() > 1e-12 * pivots.maxCoeff())) return false;
  x = s.asDiagonal() * ldlt.solve(s.asDiagonal() * b);
  return x.allFinite();
}

// One point of the grid: the linear parameters (p0, v0, k[, k_neg]) and their residual.
struct Point {
  double tau = 0.0, d = 0.0, sse = kInf;
  Eigen::VectorXd x;
};

class Search {
 public:
  explicit Search(const Record& r) : r_(r), a_(static_cast<Eigen::Index>(r.t.size()), r.cols()) {}

  Eigen::Index rows() const { return a_.rows(); }

  Point evaluate(double tau, double d) {
    Point p{tau, d, kInf, {}};
    regressors(r_, tau, d, a_);
    Eigen::MatrixXd x;
    if (!solve_scaled(a_.transpose() * a_, a_.transpose() * r_.y, x)) return p;
    p.x = x.col(0);
    p.sse = (r_.y - a_ * p.x).squaredNorm();
    return p;
  }

  // The model's positions at the full parameter vector (see parameters()).
  Eigen::VectorXd predict(const Eigen::VectorXd& theta) {
    regressors(r_, theta(2), theta(3), a_);
    Eigen::VectorXd lin(r_.cols());
    lin(0) = theta(4);
    lin(1) = theta(5);
    lin(2) = theta(0);
    if (r_.two_gains) lin(3) = theta(1);
    return a_ * lin;
  }

 private:
  const Record& r_;
  Eigen::MatrixXd a_;
};

// n points from lo to hi, evenly in log when log_scale (lo > 0).
std::vector<double> grid(double lo, double hi, int n, bool log_scale) {
  if (!(hi > lo) || n < 2) return {lo};
  std::vector<double> g(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const double f = static_cast<double>(i) / (n - 1);
    g[static_cast<std::size_t>(i)] = log_scale ? lo * std::pow(hi / lo, f) : lo + (hi - lo) * f;
  }
  return g;
}

struct GridResult {
  Point best;
  bool at_inner_edge = false;  // the best lies on the window's edge short of the search bounds
};

GridResult search_grid(Search& s, const std::vector<double>& taus, const std::vector<double>& ds,
                       const FitOptions& o) {
  GridResult g;
  std::size_t bi = 0, bj = 0;
  for (std::size_t i = 0; i < taus.size(); ++i) {
    for (std::size_t j = 0; j < ds.size(); ++j) {
      Point p = s.evaluate(taus[i], ds[j]);
      if (p.sse < g.best.sse) {
        g.best = std::move(p);
        bi = i;
        bj = j;
      }
    }
  }
  auto inner = [](std::size_t k, const std::vector<double>& v, double lo, double hi) {
    return v.size() > 1 && ((k == 0 && v.front() > lo) || (k + 1 == v.size() && v.back() < hi));
  };
  g.at_inner_edge = std::isfinite(g.best.sse) && (inner(bi, taus, o.tau_min_s, o.tau_max_s) ||
                                                  inner(bj, ds, o.delay_min_s, o.delay_max_s));
  return g;
}

// The coarse grid over the whole range, then windows of +-2 steps around the best, each with a
// step a quarter of the last (re-centred while the best sits on a window's inner edge), down to
// steps of at most 1 ms and 1 % in tau.
Point search(Search& s, const FitOptions& o) {
  constexpr int kCoarseTaus = 25, kSide = 8, kMaxRecentres = 6;
  constexpr double kCoarseDelayStep = 0.01, kFinalDelayStep = 1e-3, kFinalTauStep = 1e-2;
  const int nd =
      1 + static_cast<int>(std::ceil((o.delay_max_s - o.delay_min_s) / kCoarseDelayStep));
  Point best = search_grid(s, grid(o.tau_min_s, o.tau_max_s, kCoarseTaus, true),
                           grid(o.delay_min_s, o.delay_max_s, nd, false), o)
                   .best;
  double tau_step = std::log(o.tau_max_s / o.tau_min_s) / (kCoarseTaus - 1);  // in log tau
  double d_step = (o.delay_max_s - o.delay_min_s) / std::max(nd - 1, 1);
  while (std::isfinite(best.sse) && (d_step > kFinalDelayStep || tau_step > kFinalTauStep)) {
    const double hw_tau = 2.0 * tau_step, hw_d = 2.0 * d_step;
    for (int r = 0; r <= kMaxRecentres; ++r) {
      const auto taus =
          grid(std::max(o.tau_min_s, best.tau * std::exp(-hw_tau)),
               std::min(o.tau_max_s, best.tau * std::exp(hw_tau)), 2 * kSide + 1, true);
      const auto ds = grid(std::max(o.delay_min_s, best.d - hw_d),
                           std::min(o.delay_max_s, best.d + hw_d), 2 * kSide + 1, false);
      GridResult g = search_grid(s, taus, ds, o);
      if (g.best.sse < best.sse) best = std::move(g.best);
      if (!g.at_inner_edge) break;
    }
    tau_step = hw_tau / kSide;
    d_step = hw_d / kSide;
  }
  return best;
}

// Checks the inputs and builds the record; an error message when they cannot be fitted.
std::string make_record(std::span<const CommandSample> commands,
                        std::span<const PositionSample> positions, const FitOptions& o, Record& r) {
  if (!(o.tau_min_s > 0.0) || !(o.tau_max_s >= o.tau_min_s) || !(o.delay_min_s >= 0.0) ||
      !(o.delay_max_s >= o.delay_min_s) || !std::isfinite(o.tau_max_s) ||
      !std::isfinite(o.delay_max_s))
    return "bad search range (need 0 < tau_min <= tau_max, 0 <= delay_min <= delay_max)";
  if (positions.size() < std::max<std::size_t>(o.min_samples, 2))
    return "too few samples: " + std::to_string(positions.size()) + " measurements, need " +
           std::to_string(std::max<std::size_t>(o.min_samples, 2));
  if (commands.empty()) return "no commands";
  for (std::size_t i = 0; i < positions.size(); ++i) {
    if (!std::isfinite(positions[i].t) || !std::isfinite(positions[i].p))
      return "non-finite measurement at index " + std::to_string(i);
    if (i > 0 && positions[i].t < positions[i - 1].t)
      return "measurements not sorted by time at index " + std::to_string(i);
  }
  for (std::size_t i = 0; i < commands.size(); ++i) {
    if (!std::isfinite(commands[i].t) || !std::isfinite(commands[i].u))
      return "non-finite command at index " + std::to_string(i);
    if (i > 0 && commands[i].t < commands[i - 1].t)
      return "commands not sorted by time at index " + std::to_string(i);
  }
  bool any = false, pos = false, neg = false;
  double last = 0.0;
  const double reach = positions.back().t - o.delay_min_s;  // later commands act on nothing
  for (const CommandSample& c : commands) {
    any = any || c.u != 0.0;
    if (c.t <= reach) {
      pos = pos || c.u > 0.0;
      neg = neg || c.u < 0.0;
    }
    if (c.u != last) r.changes.push_back(c);
    last = c.u;
  }
  if (!any) return "commands are all zero";
  r.two_gains = o.asymmetric && pos && neg;
  r.t.resize(positions.size());
  r.y.resize(static_cast<Eigen::Index>(positions.size()));
  for (std::size_t i = 0; i < positions.size(); ++i) {
    r.t[i] = positions[i].t;
    r.y(static_cast<Eigen::Index>(i)) = positions[i].p;
  }
  return {};
}

// The full parameter vector theta = (k, k_neg, tau, d, p0, v0) and the indices that are free
// (k_neg is not with one gain).
std::vector<int> free_parameters(const Record& r) {
  return r.two_gains ? std::vector<int>{0, 1, 2, 3, 4, 5} : std::vector<int>{0, 2, 3, 4, 5};
}

// The Jacobian of the model's positions in the free parameters, by central differences.
Eigen::MatrixXd jacobian(Search& s, const Eigen::VectorXd& theta, const std::vector<int>& free) {
  Eigen::MatrixXd jac(s.rows(), static_cast<Eigen::Index>(free.size()));
  for (std::size_t c = 0; c < free.size(); ++c) {
    const int k = free[c];
    const double h = k == 3 ? 1e-5 : 1e-5 * std::max(std::abs(theta(k)), 1e-3);
    Eigen::VectorXd up = theta, down = theta;
    up(k) += h;
    down(k) -= h;
    jac.col(static_cast<Eigen::Index>(c)) = (s.predict(up) - s.predict(down)) / (2.0 * h);
  }
  return jac;
}

// Levenberg-Marquardt steps over all free parameters from the grid's best (tau and d kept in
// their search ranges), until the residual stops falling by 1e-12 of itself. A grid, however
// fine, samples the narrow diagonal valley of (tau, d) unevenly; this finds its floor.
double polish(Search& s, const Record& r, const FitOptions& o, Eigen::VectorXd& theta, double sse) {
  constexpr int kMaxIterations = 30;
  const std::vector<int> free = free_parameters(r);
  double lambda = 1e-3;
  for (int it = 0; it < kMaxIterations; ++it) {
    const Eigen::MatrixXd jac = jacobian(s, theta, free);
    const Eigen::MatrixXd jtj = jac.transpose() * jac;
    const Eigen::VectorXd g = jac.transpose() * (r.y - s.predict(theta));
    bool improved = false;
    double fall = 0.0;
    for (; lambda < 1e8 && !improved; lambda *= 10.0) {
      Eigen::MatrixXd m = jtj;
      m.diagonal() *= 1.0 + lambda;
      Eigen::MatrixXd step;
      if (!solve_scaled(m, g, step)) continue;
      Eigen::VectorXd cand = theta;
      for (std::size_t c = 0; c < free.size(); ++c)
        cand(free[c]) += step(static_cast<Eigen::Index>(c), 0);
      cand(2) = std::clamp(cand(2), o.tau_min_s, o.tau_max_s);
      cand(3) = std::clamp(cand(3), o.delay_min_s, o.delay_max_s);
      const double cand_sse = (r.y - s.predict(cand)).squaredNorm();
      if (cand_sse < sse) {
        fall = (sse - cand_sse) / sse;
        theta = cand;
        sse = cand_sse;
        improved = true;
      }
    }
    lambda = std::max(lambda / 100.0, 1e-9);  // the loop's last *10, and one step bolder
    if (!improved || fall < 1e-12) break;
  }
  return sse;
}

}  // namespace

AxisFit fit_axis(std::span<const CommandSample> commands, std::span<const PositionSample> positions,
                 const FitOptions& options) {
  AxisFit fit;
  fit.samples = positions.size();
  Record r;
  fit.error = make_record(commands, positions, options, r);
  if (!fit.error.empty()) return fit;

  Search s(r);
  const Point best = search(s, options);
  if (!std::isfinite(best.sse)) {
    fit.error = "singular normal equations at every (tau, d): the commands do not reach the record";
    return fit;
  }
  Eigen::VectorXd theta(6);
  theta << best.x(2), r.two_gains ? best.x(3) : 0.0, best.tau, best.d, best.x(0), best.x(1);
  const double sse = polish(s, r, options, theta, best.sse);
  fit.model.k = theta(0);
  fit.model.k_neg = theta(1);
  fit.model.tau_s = theta(2);
  fit.model.delay_s = theta(3);
  const auto n = static_cast<double>(positions.size());
  fit.rms_m = std::sqrt(sse / n);
  if (!(fit.model.k > 0.0) || (r.two_gains && !(fit.model.k_neg > 0.0))) {
    fit.error = "fitted gain not positive (k " + std::to_string(fit.model.k) + ", k_neg " +
                std::to_string(fit.model.k_neg) + ")";
    return fit;
  }

  // Linearised standard errors: sigma^2 (J^T J)^-1 at the optimum.
  const std::vector<int> free = free_parameters(r);
  const auto np = static_cast<Eigen::Index>(free.size());
  const Eigen::MatrixXd jac = jacobian(s, theta, free);
  const double sigma2 = sse / (n - static_cast<double>(np));
  Eigen::MatrixXd cov;
  const bool determined =
      solve_scaled(jac.transpose() * jac, Eigen::MatrixXd::Identity(np, np), cov);
  auto sd = [&](int k) {
    const auto it = std::find(free.begin(), free.end(), k);
    if (it == free.end()) return 0.0;
    if (!determined) return kInf;
    const auto c = static_cast<Eigen::Index>(it - free.begin());
    return std::sqrt(sigma2 * std::max(cov(c, c), 0.0));
  };
  fit.k_sd = sd(0);
  fit.k_neg_sd = sd(1);
  fit.tau_sd = sd(2);
  fit.delay_sd = sd(3);
  const Eigen::VectorXd model = s.predict(theta);
  fit.model_p.assign(model.data(), model.data() + model.size());
  fit.ok = true;
  return fit;
}

}  // namespace skein::core
