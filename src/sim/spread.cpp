// Per-drone dynamics spread and its truth file (see spread.hpp for the draws).
#include "skein/sim/spread.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <nlohmann/json.hpp>
#include <random>
#include <stdexcept>

namespace skein::sim {

namespace {

/// A generator seeded by (seed, i) only: drone i's draw is the same whatever the fleet size.
std::mt19937_64 drone_rng(std::uint64_t seed, std::size_t i) {
  const auto k = static_cast<std::uint64_t>(i);
  std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                    static_cast<std::uint32_t>(k), static_cast<std::uint32_t>(k >> 32)};
  return std::mt19937_64(seq);
}

/// U(lo, hi) from the top 53 bits (portable, unlike std::uniform_real_distribution); lo when
/// lo == hi.
double uniform(std::mt19937_64& g, double lo, double hi) {
  const double u = static_cast<double>(g() >> 11) * 0x1.0p-53;  // [0, 1)
  return lo + (hi - lo) * u;
}

nlohmann::json axis_json(const core::AxisModel& a) {
  return {{"k", a.k}, {"tau_s", a.tau_s}, {"delay_s", a.delay_s}};
}

}  // namespace

Dynamics drone_dynamics(const Dynamics& nominal, const DynamicsSpread& spread, std::size_t i) {
  Dynamics d = nominal;
  if (!spread.enabled) return d;
  std::mt19937_64 g = drone_rng(spread.seed, i);
  const double p = spread.k_pct / 100.0;
  d.full_stick_xy_mps = nominal.full_stick_xy_mps * uniform(g, 1.0 - p, 1.0 + p);
  d.full_stick_lateral_mps = lateral_full_stick_mps(nominal) * uniform(g, 1.0 - p, 1.0 + p);
  d.full_stick_z_mps = nominal.full_stick_z_mps * uniform(g, 1.0 - p, 1.0 + p);
  d.full_stick_yaw_rps = nominal.full_stick_yaw_rps * uniform(g, 1.0 - p, 1.0 + p);
  d.tau_xy_s = uniform(g, spread.tau_min_s, spread.tau_max_s);
  d.tau_lateral_s = uniform(g, spread.tau_min_s, spread.tau_max_s);
  d.tau_z_s = uniform(g, spread.tau_min_s, spread.tau_max_s);
  d.tau_yaw_s =
      uniform(g, spread.tau_min_s, spread.tau_max_s) * (nominal.tau_yaw_s / nominal.tau_xy_s);
  d.delay_s = uniform(g, spread.delay_min_s, spread.delay_max_s);
  return d;
}

std::vector<Dynamics> fleet_dynamics(const Dynamics& nominal, const DynamicsSpread& spread,
                                     std::size_t n) {
  std::vector<Dynamics> out;
  if (!spread.enabled) return out;
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i) out.push_back(drone_dynamics(nominal, spread, i));
  return out;
}

core::DroneModel axis_truth(const Dynamics& d) {
  core::DroneModel m;
  m.x = {d.full_stick_xy_mps / 100.0, 0.0, d.tau_xy_s, d.delay_s};
  m.y = {lateral_full_stick_mps(d) / 100.0, 0.0, lateral_tau_s(d), d.delay_s};
  m.z = {d.full_stick_z_mps / 100.0, 0.0, d.tau_z_s, d.delay_s};
  m.yaw = {d.full_stick_yaw_rps / 100.0, 0.0, d.tau_yaw_s, d.delay_s};
  return m;
}

std::string truth_json(const std::vector<config::DroneConfig>& drones, const World& world,
                       const DynamicsSpread& spread) {
  nlohmann::json list = nlohmann::json::array();
  for (std::size_t i = 0; i < drones.size() && i < world.size(); ++i) {
    const core::DroneModel m = axis_truth(world.dynamics(i));
    nlohmann::json d = {{"name", drones[i].name}, {"ip", drones[i].ip}};
    for (core::Axis a : core::kAllAxes)
      d[std::string(core::name_of(core::kAxisNames, a))] = axis_json(m.axis(a));
    list.push_back(std::move(d));
  }
  const nlohmann::json j = {{"spread", spread.enabled}, {"seed", spread.seed}, {"drones", list}};
  return j.dump(2) + "\n";
}

std::string truth_line(const std::string& name, const core::DroneModel& m) {
  std::string out = name + " dynamics:";
  for (core::Axis a : core::kAllAxes) {
    const core::AxisModel& x = m.axis(a);
    char buf[96];
    std::snprintf(buf, sizeof buf, " %s k %.5f tau %.3f s,",
                  core::name_of(core::kAxisNames, a).data(), x.k, x.tau_s);
    out += buf;
  }
  char buf[48];
  std::snprintf(buf, sizeof buf, " delay %.3f s", m.x.delay_s);
  return out + buf;
}

void write_truth_file(const std::string& path, const std::vector<config::DroneConfig>& drones,
                      const World& world, const DynamicsSpread& spread) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f)
    throw std::runtime_error("truth file: cannot open '" + path + "': " + std::strerror(errno));
  const std::string text = truth_json(drones, world, spread);
  const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  if (std::fclose(f) != 0 || !ok)
    throw std::runtime_error("truth file: cannot write '" + path + "'");
}

}  // namespace skein::sim
