#include "skein/bench/lab.hpp"

#include <algorithm>
#include <sstream>
#include <string>

#include "skein/sim/sim_config.hpp"

namespace skein::bench {

void grid_pos(int n, int i, double& x, double& y) {
  const int cols = std::min(n, 10);
  x = -static_cast<double>(i / 10);
  y = (cols - 1) / 2.0 - static_cast<double>(i % 10);
}

std::string lab_yaml(int n, double rate_hz, bool fifo, bool align, const std::string& dir,
                     int loop_cpu, int io_cpu, int nice, int frame_spin_us, int rc_chunk) {
  std::ostringstream y;
  y << "drones:\n";
  for (int i = 1; i <= n; ++i)
    y << "  - {name: uav" << i << ", ip: " << sim::lab_drone_ip(i) << ", body_id: " << i
      << ", body_name: uav" << i << "}\n";
  double x0, y0;
  grid_pos(n, 0, x0, y0);
  y << "leader: uav1\n"
    << "mocap: {protocol: natnet, server_ip: " << kServerIp
    << ", local_ip: 127.0.0.1, command_port: " << kCommandPort << ", data_port: " << kDataPort
    << ", vrpn_port: " << kVrpnPort << ", multicast: false, rate_hz: 120, up_axis: z}\n"
    << "tello: {local_ip: 127.0.0.1, command_local_port: " << kTelloLocalPort
    << ", state_port: " << kStatePort << ", drone_port: " << kDronePort << "}\n"
    << "loop: {rate_hz: " << rate_hz << ", align_to_mocap: " << (align ? "true" : "false")
    << ", sched_fifo: " << (fifo ? "true" : "false") << ", priority: 80"
    << (loop_cpu >= 0 ? ", cpu: " + std::to_string(loop_cpu) : std::string())
    << (nice != 0 ? ", nice: " + std::to_string(nice) : std::string())
    << (frame_spin_us >= 0 ? ", frame_spin_us: " + std::to_string(frame_spin_us) : std::string())
    << (rc_chunk >= 0 ? ", rc_chunk: " + std::to_string(rc_chunk) : std::string()) << "}\n"
    << "control:\n"
    << "  xy:  {kp: 60, ki: 8, kd: 30, u_max: 60, nu: 0.7, e_max: 0.3, anti_windup: multi_type, "
       "d_cutoff_hz: 5}\n"
    << "  z:   {kp: 80, ki: 10, kd: 10, u_max: 60, nu: 0.7, e_max: 0.2, anti_windup: multi_type, "
       "d_cutoff_hz: 5}\n"
    << "  yaw: {kp: 80, ki: 5, kd: 0, u_max: 50, nu: 0.7, e_max: 0.3, anti_windup: multi_type}\n"
    << "  takeoff_altitude_m: 1.0\n  form_up_s: 2.0\n";
  if (n == 1)  // no followers: a generated formation with no slots
    y << "formations:\n  grid:\n    generate: {shape: line, spacing: 1.0}\n";
  if (n > 1) {
    y << "formations:\n  grid:\n    slots:\n";
    for (int i = 1; i < n; ++i) {
      double x, yy;
      grid_pos(n, i, x, yy);
      y << "      uav" << i + 1 << ": [" << x - x0 << ", " << yy - y0 << "]\n";
    }
  }
  if (io_cpu >= 0) y << "io: {cpu: " << io_cpu << "}\n";
  y << "default_formation: grid\n";
  y << "trajectories:\n"
    << "  circle: {kind: circle, center: [" << x0 << ", " << y0
    << ", 1.0], radius: 0.5, speed: 0.3, yaw_deg: 0, ramp_s: 1.0}\n"
    << "default_trajectory: circle\n"
    << "safety: {geofence_min: [-20, -20, 0], geofence_max: [20, 20, 3]}\n"
    // All at once: a staggered takeoff (~1.7 s per drone in the sim) would keep a 50-drone fleet
    // on the ground for minutes; the loop's per-tick checks (telemetry) stay on.
    << "flight_checks: {staggered_takeoff: false}\n"
    << "control_socket: {path: " << dir << "/skeind.sock}\n"
    << "flight_log: {enabled: true, directory: " << dir << "/flights}\n"
    << "sim: {seed: 1, control: 127.0.0.1:" << kFaultPort << "}\n";
  return y.str();
}

std::string dds_section(int domain, const char* id, const char* remote) {
  return std::string("dds:\n  enabled: true\n  namespace: /skein\n  domain: ") +
         std::to_string(domain) + "\n  interface: lo\n  peers: [127.0.0.1]\n  daemon_id: " + id +
         "\n" + (remote ? std::string("  remote_leader: ") + remote + "\n" : "");
}

}  // namespace skein::bench
