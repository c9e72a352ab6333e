// skein-bench's remote section (issue 15, several daemons): the remote-leader latency. One
// skein-sim serves four drones; in one child process (`skein-bench --child-remote`) two
// daemon::FlightStacks, each with its DDS bridge (dds::make_bridge, as skeind runs it), fly side
// by side on loopback: daemon A (uav1 the leader, uav2) and daemon B (uav3, uav4: followers of
// A's leader, dds.remote_leader; tello/mocap local_ip 127.0.0.3), DDS domain kRemoteDomain on
// the loopback-only CYCLONEDDS_URI the integration tests use. Over the measured window the
// sniffer times every rc datagram to B's drones on lo; B's timing.csv says which leader sample
// (its capture stamp on A's CLOCK_MONOTONIC, remote_capture_ns) the tick that sent it flew by.
// A plain share reader in B's process (ShareProbe) times each leader share apart from B's
// tick phase: its age at A's send and capture -> read at B.
// Both daemons are on one machine, hence one CLOCK_MONOTONIC: a two-machine figure would need
// the clocks synchronised (PTP/chrony) and is not what this measures.
// Built with Cyclone DDS only; without it the section reports {"error": "built without Cyclone
// DDS"}. Not control-loop safe.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

namespace skein::bench {

struct RunContext;

inline constexpr int kRemoteDomain = 44;  // DDS domain id of the remote section's daemons

/// The run itself (in the child): the figures, or {"error": why}.
nlohmann::json remote_child_run(const std::string& sim, double seconds);

/// Fills out["remote_leader"]: `self --child-remote` once (its JSON and the machine's load).
void run_remote(const RunContext& c, nlohmann::json& out);

}  // namespace skein::bench
