// The simulated lab for integration tests: a real skein-sim and skeind on loopback (the lab of
// config/sim.yaml), commanded with the real skeinctl, with the sim's ground truth to check
// against. Shared by the flight and operator-surface tests.
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "proc.hpp"
#include "skein/config/loader.hpp"

namespace skein::itest {

using namespace std::chrono_literals;

inline const std::string kBin = SKEIN_BIN_DIR;

struct GtRow {
  double t = 0, x = 0, y = 0, z = 0, yaw = 0;
  std::string motor;
};

/// Every complete ground-truth row, per drone.
inline std::map<std::string, std::vector<GtRow>> read_gt(const std::string& path) {
  std::map<std::string, std::vector<GtRow>> out;
  std::istringstream in(skein::itest::slurp(path));
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) f.push_back(cell);
    if (f.size() != 10) continue;  // a row being written
    GtRow r;
    try {
      r.t = std::stod(f[0]);
      r.x = std::stod(f[2]);
      r.y = std::stod(f[3]);
      r.z = std::stod(f[4]);
      r.yaw = std::stod(f[5]);
    } catch (...) {
      continue;
    }
    r.motor = f[9];
    out[f[1]].push_back(r);
  }
  return out;
}

/// Sends one fault line to the sim's fault endpoint (sim.control in config/sim.yaml) and returns
/// its reply ("ok" or "error ..."; "" if none came within 3 s).
inline std::string fault(const std::string& line) {
  const int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return "";
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(9900);
  a.sin_addr.s_addr = htonl(0x7F000001);  // 127.0.0.1
  std::string reply;
  if (sendto(fd, line.data(), line.size(), 0, reinterpret_cast<sockaddr*>(&a), sizeof a) ==
      static_cast<ssize_t>(line.size())) {
    pollfd p{fd, POLLIN, 0};
    if (poll(&p, 1, 3000) > 0) {
      char buf[512];
      const ssize_t n = recv(fd, buf, sizeof buf, 0);
      if (n > 0) reply.assign(buf, static_cast<std::size_t>(n));
    }
  }
  close(fd);
  UNSCOPED_INFO("fault '" << line << "' -> " << reply);
  return reply;
}

/// config/sim.yaml without its `dds:` section (up to the next blank line): every lab flight but
/// the DDS tests' (tests/integration/dds, which add their own with a domain of their own) flies
/// without DDS, as before it existed, in builds with and without Cyclone DDS.
inline void strip_dds_section(std::string& yaml) {
  const auto p = yaml.find("\ndds:\n");
  if (p == std::string::npos) return;
  const auto e = yaml.find("\n\n", p + 1);
  yaml.erase(p + 1, e == std::string::npos ? std::string::npos : e + 1 - p);
}

class Lab {
 public:
  /// `edit_yaml` may change config/sim.yaml's text before both processes read it;
  /// `edit_daemon_yaml` then changes skeind's copy only (a lab the config does not describe:
  /// swapped addresses or bodies). `cfg` is the sim's config.
  explicit Lab(const std::string& protocol,
               std::vector<std::pair<std::string, std::string>> env = {}, bool debug_stall = false,
               bool with_sim = true, const std::function<void(std::string&)>& edit_yaml = {},
               const std::function<void(std::string&)>& edit_daemon_yaml = {},
               bool wait_linked = true) {
    std::string yaml = skein::itest::slurp(std::string(SKEIN_SOURCE_DIR) + "/config/sim.yaml");
    strip_dds_section(yaml);
    if (edit_yaml) edit_yaml(yaml);
    if (protocol == "vrpn") {
      const auto p = yaml.find("\n  protocol: natnet");
      REQUIRE(p != std::string::npos);
      yaml.replace(p, 19, "\n  protocol: vrpn  ");
    }
    cfg_path = dir / "sim.yaml";
    std::ofstream(cfg_path) << yaml;
    auto loaded = skein::config::load_config_file(cfg_path);
    INFO(skein::config::format_errors(loaded.errors));
    REQUIRE(loaded.ok());
    cfg = *loaded.config;
    std::string daemon_cfg = cfg_path;
    if (edit_daemon_yaml) {
      edit_daemon_yaml(yaml);
      daemon_cfg = dir / "skeind.yaml";
      std::ofstream(daemon_cfg) << yaml;
    }
    if (with_sim) {
      sim = std::make_unique<Process>(
          std::vector<std::string>{kBin + "/skein-sim", "--config", cfg_path, "--mocap", protocol,
                                   "--ground-truth", gt()},
          dir / "sim.out", dir / "sim.err");
      const bool ready = sim->wait_output("skein-sim ready", 30s);
      INFO("skein-sim: " << sim->out() << sim->err());
      REQUIRE(ready);
    }
    std::vector<std::string> args{kBin + "/skeind", "--config",  daemon_cfg,     "--socket",
                                  sock(),           "--log-dir", dir / "flights"};
    if (debug_stall) args.push_back("--debug-allow-stall");
    daemon = std::make_unique<Process>(args, dir / "skeind.out", dir / "skeind.err", env);
    const bool up = wait_until([&] { return status().contains("state"); }, 30s);
    INFO(daemon->err());
    REQUIRE(up);
    // Every drone linked and seen by the mocap before a test commands anything (`wait_linked`
    // false: a test of a lab that is not right yet, e.g. a drone still on its own access point).
    if (with_sim && wait_linked) {
      const bool ready = wait_until(
          [&] {
            const auto s = status();
            if (!s.contains("drones") || s["drones"].size() != cfg.drones.size()) return false;
            for (const auto& d : s["drones"])
              if (d.value("link", "") != "ok" || d.value("mocap_age_ms", -1.0) < 0 ||
                  d.value("mocap_age_ms", -1.0) > 200)
                return false;
            return true;
          },
          30s, 250ms);
      INFO(status().dump());
      REQUIRE(ready);
    }
  }
  ~Lab() {
    if (daemon) {
      daemon->signal(SIGTERM);
      daemon->wait_exit(60s);
    }
    if (sim) {
      sim->signal(SIGTERM);
      sim->wait_exit(10s);
    }
  }

  std::string sock() const { return dir / "skeind.sock"; }
  /// The newest flight's log directory under the daemon's log dir ("" if none).
  std::string flight_dir() const {
    std::string newest;
    for (const auto& e : std::filesystem::directory_iterator(dir / "flights"))
      if (e.is_directory() && e.path().string() > newest) newest = e.path().string();
    return newest;
  }
  std::string gt() const { return dir / "gt.csv"; }
  std::string ctl_cmd(const std::string& args) const {
    return kBin + "/skeinctl --socket '" + sock() + "' " + args + " 2>&1";
  }
  int ctl(const std::string& args) {
    auto [rc, out] = skein::itest::run(ctl_cmd(args));
    last_ctl = out;
    UNSCOPED_INFO("skeinctl " << args << " -> " << rc << ": " << out);
    return rc;
  }
  nlohmann::json status() {
    auto [rc, out] =
        skein::itest::run(kBin + "/skeinctl --socket '" + sock() + "' --json status 2>/dev/null");
    const auto j = nlohmann::json::parse(out, nullptr, false);
    if (rc != 0 || !j.is_object()) return nlohmann::json::object();
    if (j.contains("status")) return j["status"];
    return j;
  }
  std::string state() {
    const auto s = status();
    return s.contains("state") && s["state"].is_string() ? s["state"].get<std::string>() : "";
  }
  bool wait_state(const std::string& want, std::chrono::milliseconds timeout) {
    return wait_until([&] { return state() == want; }, timeout, 250ms);
  }

  /// Max distance of any follower from its nearest slot of `formation` (leader frame, ground
  /// truth, the latest rows); a set-wise match because the switch assignment may permute.
  double slot_error(const std::string& formation) {
    const auto rows = read_gt(gt());
    const auto& L = rows.at(cfg.leader).back();
    const skein::config::FormationSpec* spec = nullptr;
    for (const auto& f : cfg.formations)
      if (f.name == formation) spec = &f;
    REQUIRE(spec != nullptr);
    std::vector<bool> used(spec->slots.size(), false);
    double worst = 0;
    for (const auto& d : cfg.drones) {
      if (d.name == cfg.leader) continue;
      const auto& F = rows.at(d.name).back();
      const double dx = F.x - L.x, dy = F.y - L.y;
      const double lx = std::cos(L.yaw) * dx + std::sin(L.yaw) * dy;
      const double ly = -std::sin(L.yaw) * dx + std::cos(L.yaw) * dy;
      double best = 1e9;
      std::size_t best_k = 0;
      for (std::size_t k = 0; k < spec->slots.size(); ++k) {
        if (used[k]) continue;
        const double e = std::hypot(lx - spec->slots[k].lx, ly - spec->slots[k].ly);
        if (e < best) best = e, best_k = k;
      }
      if (best < 1e9) used[best_k] = true;
      worst = std::max(worst, best);
    }
    return worst;
  }

  /// The smallest centre-to-centre distance between two airborne drones over the ground truth.
  double min_separation() {
    const auto rows = read_gt(gt());
    std::vector<const std::vector<GtRow>*> v;
    for (const auto& [name, r] : rows) v.push_back(&r);
    double best = 1e9;
    for (std::size_t a = 0; a < v.size(); ++a)
      for (std::size_t b = a + 1; b < v.size(); ++b) {
        const std::size_t n = std::min(v[a]->size(), v[b]->size());
        for (std::size_t k = 0; k < n; ++k) {
          const auto &p = (*v[a])[k], &q = (*v[b])[k];
          if (p.z < 0.2 || q.z < 0.2) continue;
          best = std::min(best, std::sqrt((p.x - q.x) * (p.x - q.x) + (p.y - q.y) * (p.y - q.y) +
                                          (p.z - q.z) * (p.z - q.z)));
        }
      }
    return best;
  }

  bool all_landed_in_gt() {
    const auto rows = read_gt(gt());
    if (rows.size() != cfg.drones.size()) return false;
    for (const auto& [name, r] : rows)
      if (r.empty() || r.back().motor != "landed" || r.back().z > 0.05) return false;
    return true;
  }
  /// Each drone's last ground-truth row ("uav1: landed z 0.00 at 41.2 s"), for a failure's INFO.
  std::string gt_summary() {
    std::ostringstream o;
    for (const auto& [name, r] : read_gt(gt()))
      if (!r.empty())
        o << name << ": " << r.back().motor << " z " << r.back().z << " at " << r.back().t
          << " s\n";
    return o.str();
  }
  bool any_airborne_in_gt() {
    const auto rows = read_gt(gt());
    for (const auto& [name, r] : rows)
      if (!r.empty() && r.back().z > 0.5) return true;
    return false;
  }

  TempDir dir;
  std::string cfg_path;
  skein::config::Config cfg;
  std::unique_ptr<Process> sim, daemon;
  std::string last_ctl;
};

}  // namespace skein::itest
