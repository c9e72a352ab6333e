// Outgoing UDP datagrams of one socket, queued and sent with one sendmmsg(2) per chunk (issue
// #18): FleetIo's I/O thread queues every datagram that one event (a loop wake-up, a timer tick,
// a received reply) makes its Links send, then flushes once, so a tick's rc to N drones costs
// ceil(N / kChunk) syscalls instead of N. Storage is reserved at construction, so add() and
// flush() never allocate. I/O thread only (one thread owns a batch and its socket's sends).
#pragma once

#include <netinet/in.h>
#include <sys/socket.h>

#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

namespace skein::tello {

class SendBatch {
 public:
  /// The most datagrams one sendmmsg(2) call takes: the kernel's own cap (UIO_MAXIOV, 1024;
  /// sendmmsg sends no more than that per call), so a tick's rc to 1000 drones is one call.
  static constexpr std::size_t kChunk = 1024;

  struct Stats {
    std::uint64_t datagrams = 0;  // handed to the kernel
    std::uint64_t syscalls = 0;   // sendmmsg calls made
    std::uint64_t errors = 0;     // datagrams the kernel refused (dropped, like a lost datagram)
  };

  /// `fd`: a bound, non-blocking UDP socket (not owned). Room for `capacity` datagrams of up to
  /// `max_bytes` each; a full batch flushes itself before it queues more.
  SendBatch(int fd, std::size_t capacity, std::size_t max_bytes);

  /// Queues one datagram to ipv4:port (host byte order); an empty or longer than max_bytes one
  /// is refused (counted in errors). Cheap: a copy into reserved storage.
  void add(std::uint32_t ipv4, std::uint16_t port, std::string_view datagram) noexcept;
  /// Sends everything queued, in chunks of at most kChunk; a datagram the kernel refuses
  /// (EAGAIN when the socket buffer is full, EPERM from a firewall, ...) is counted in errors and
  /// skipped, and the rest still go. Returns the number of sendmmsg calls made.
  std::size_t flush() noexcept;

  std::size_t queued() const noexcept { return count_; }
  const Stats& stats() const noexcept { return stats_; }

 private:
  int fd_;
  std::size_t max_bytes_;
  std::size_t count_ = 0;
  std::vector<char> bytes_;  // capacity * max_bytes: datagram k at k * max_bytes
  std::vector<sockaddr_in> to_;
  std::vector<iovec> iov_;
  std::vector<mmsghdr> msgs_;
  Stats stats_;
};

}  // namespace skein::tello
