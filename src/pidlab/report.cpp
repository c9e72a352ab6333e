#include "skein/pidlab/report.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>

namespace skein::pidlab {

namespace {

using core::to_string;

nlohmann::json ms_or_null(const std::optional<double>& s) {
  return s ? nlohmann::json(std::round(*s * 1e6) / 1e3) : nlohmann::json(nullptr);  // ms, 1 us
}

std::string ms_text(const std::optional<double>& s) {
  char buf[32];
  if (!s) return "-";
  std::snprintf(buf, sizeof buf, "%.0f", *s * 1000.0);
  return buf;
}

/// printf into a std::string.
template <typename... A>
void append(std::string& out, const char* fmt, A... a) {
  char buf[512];
  std::snprintf(buf, sizeof buf, fmt, a...);
  out += buf;
}

}  // namespace

bool write_csv(const std::string& path, const std::vector<pidlab::StrategyResult>& rs) {
  std::ofstream f(path);
  if (!f) return false;
  f << "t_ms,setpoint";
  for (const auto& r : rs) {
    const auto n = to_string(r.trace.strategy);
    f << ',' << n << "_output," << n << "_error," << n << "_u";
  }
  f << '\n';
  const auto& t0 = rs.front().trace;
  char buf[64];
  for (std::size_t k = 0; k < t0.t_s.size(); ++k) {
    std::snprintf(buf, sizeof buf, "%.3f,%.6g", t0.t_s[k] * 1000.0, t0.setpoint[k]);
    f << buf;
    for (const auto& r : rs) {
      std::snprintf(buf, sizeof buf, ",%.6g,%.6g,%.6g", r.trace.output[k], r.trace.error[k],
                    r.trace.command[k]);
      f << buf;
    }
    f << '\n';
  }
  f.flush();
  return static_cast<bool>(f);
}

nlohmann::json metrics_json(const std::vector<StrategyResult>& rs) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& r : rs) {
    const auto& m = r.metrics;
    j[std::string(to_string(r.trace.strategy))] = {
        {"overshoot_pct", m.overshoot_pct},
        {"rise_time_ms", ms_or_null(m.rise_time_s)},
        {"settling_time_ms", ms_or_null(m.settling_time_s)},
        {"iae", m.iae},
        {"recovery_time_ms", ms_or_null(m.recovery_time_s)},
    };
  }
  return j;
}

std::string metrics_table(const Plant& plant, const core::PidGains& g, const Scenario& sc,
                          double t_dist_ms, double horizon_ms, double dt_ms,
                          const std::vector<StrategyResult>& rs) {
  std::string t;
  append(t,
         "plant %s (gain %g, tau %g s, u_max %g); Kp %g Ki %g Kd %g; nu %g e_max %g "
         "i_max %g kb %g\n",
         std::string(to_string(plant.kind)).c_str(), plant.gain, plant.tau_s, plant.u_max, g.kp,
         g.ki, g.kd, g.nu, g.e_max, g.i_max, g.kb);
  append(t, "set-point %g at 0 ms, %g at %g ms, horizon %g ms, dt %g ms\n\n", sc.setpoint,
         sc.disturbance, t_dist_ms, horizon_ms, dt_ms);
  append(t, "%-17s %10s %10s %12s %10s %13s %8s\n", "strategy", "overshoot%", "rise_ms",
         "settling_ms", "iae", "recovery_ms", "max|u|");
  for (const auto& r : rs) {
    const auto& m = r.metrics;
    append(t, "%-17s %10.2f %10s %12s %10.2f %13s %8.1f\n",
           std::string(to_string(r.trace.strategy)).c_str(), m.overshoot_pct,
           ms_text(m.rise_time_s).c_str(), ms_text(m.settling_time_s).c_str(), m.iae,
           ms_text(m.recovery_time_s).c_str(), m.max_abs_command);
  }
  return t;
}

}  // namespace skein::pidlab
