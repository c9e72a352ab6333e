// The bench's simulated lab: its own loopback addresses and ports, and the YAML config that both
// the fleet run (the daemon's parts) and skein-sim read. Pure (text only).
#pragma once

#include <string>

namespace skein::bench {

// Own ports and server address, so that the bench never meets the integration tests' fixed
// ports (1510/1511/3883/8889/8890/9889/9900). Every address is loopback.
inline constexpr const char* kServerIp = "127.0.0.251";
inline constexpr int kCommandPort = 21510, kDataPort = 21511, kVrpnPort = 23883;
inline constexpr int kTelloLocalPort = 29889, kStatePort = 28890, kDronePort = 28889,
                     kFaultPort = 29900;

/// skein-sim's start grid (sim/lab.cpp start_grid, spacing 1 m): drone i at
/// (-(i / 10), (cols - 1) / 2 - i % 10). The formation "grid" keeps every follower where it took
/// off relative to the leader, so forming up needs no crossing.
void grid_pos(int n, int i, double& x, double& y);

/// The lab of n drones (uav1..uavN at sim::lab_drone_ip(1..N)), the loop at rate_hz (SCHED_FIFO
/// when `fifo`, aligned to mocap frames when `align`), the control socket and flight logs under
/// `dir`; loop.cpu / io.cpu when `loop_cpu` / `io_cpu` >= 0 (skein-bench --pin); loop.nice when
/// `nice` != 0 (skein-bench --nice); loop.frame_spin_us when `frame_spin_us` >= 0 (else the
/// config's default; skein-bench --frame-spin-us); loop.rc_chunk when `rc_chunk` >= 0
/// (skein-bench --rc-chunk).
std::string lab_yaml(int n, double rate_hz, bool fifo, bool align, const std::string& dir,
                     int loop_cpu = -1, int io_cpu = -1, int nice = 0, int frame_spin_us = -1,
                     int rc_chunk = -1);

/// DDS domain id of the fleet runs with the bridge on (skein-bench --dds on|both); the remote
/// section has its own (kRemoteDomain), the DDS integration tests theirs (41..43, 51).
inline constexpr int kBenchDdsDomain = 52;

/// The `dds:` section of a bench daemon: on, namespace /skein, `domain`, loopback only
/// (interface lo, peer 127.0.0.1; CYCLONEDDS_URI is dds/loopback.hpp's), dds.daemon_id `id`,
/// and dds.remote_leader `remote` when not null.
std::string dds_section(int domain, const char* id, const char* remote);

}  // namespace skein::bench
