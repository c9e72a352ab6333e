// The machine's floor under the latency section (issue #18): how long it takes to send one
// tick's "rc ..." datagrams to N receivers on loopback with no daemon at all, one sendto(2) per
// datagram and the same batch through tello::SendBatch (sendmmsg(2), what FleetIo does).
// Loopback runs the receive path inside the send, so this is what any sender pays on this
// machine; the daemon's mocap->rc latency reads as a multiple of it. Not control-loop safe.
#pragma once

#include <nlohmann/json.hpp>

namespace skein::bench {

/// What a latency row has that the bare floor has not (issue #18's "the same batch"): the sim's
/// receiver waiting in epoll on the drones' sockets while the batch goes out, and the bench's own
/// packet socket on `lo` (bench::Sniffer) copying every datagram. Off: the bare floor.
struct FloorLab {
  bool receiver = false;      // a thread in epoll_wait on the N sockets, reading each dry
  int receiver_priority = 0;  // > 0: that thread at SCHED_FIFO this (the sim's in a FIFO row)
  bool sniffer = false;       // a Sniffer open on `lo` (not recording: the kernel's copy only)
};

/// `batches` timed batches of `drones` datagrams each way; receivers on 127.3.x.y (this
/// section's own addresses), drained between batches (by the sender, or with `lab.receiver` by
/// the receiver thread, which the sender waits for, up to 50 ms, before its 1 ms gap).
/// {"drones", "batches", "sendto_us", "sendmmsg_us"} (per batch: min, p50, p99, max, mean), or
/// {"drones", "error"}; with a FloorLab also "lab" (what ran: receiver policy, sniffer) and
/// "received". With `fifo_priority` > 0 the batches are sent from a thread of their own at
/// SCHED_FIFO that priority (the floor of a SCHED_FIFO row: the same policy as the daemon's
/// sender), 1 ms asleep between batches (never a busy real-time thread); "policy" says what the
/// kernel gave.
nlohmann::json send_floor(int drones, int batches, int fifo_priority = 0, FloorLab lab = {});

/// The FIFO floor's priority: the lab's asio thread's (loop.priority 80 - 1, rt::chain_priorities).
inline constexpr int kFloorFifoPriority = 79;

}  // namespace skein::bench
