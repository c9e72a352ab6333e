// The drone discovery sweep (issue 13) as a pure state machine: `command` to every host address
// of the swept subnets (tello/cidr.hpp subnet_hosts), then, to each address that answered `ok`,
// `sn?`, `battery?`, `sdk?` and `wifi?`; one record per drone found. Driven by injected time
// (CLOCK_MONOTONIC ns) like Link; sends through a SweepTransport (FleetIo's command socket,
// skeinctl's own socket, a recorder in tests). Replies are matched by SOURCE address: each
// address has at most one datagram outstanding, and a reply must fit it (ok/error for `command`,
// a value/error/unknown command for a query); anything else from it (a second answer, garbage)
// is counted and ignored.
//
// Rate limits: at most rate_hz datagrams per second over all addresses (a lab network of many
// drones is no place for a burst), and min_gap_ns (Link's 120 ms command gap: Tellos drop closer
// commands) between two datagrams to ONE address. A query unanswered within reply_timeout_ns is
// given up (the next one follows); an address whose `command` is unanswered is no drone. Done
// when every address is finished, or at total_timeout_ns after the first tick.
// Allocates only in the constructor; tick/on_reply do not allocate (they may run on FleetIo's
// I/O thread), but the sweep is not control-loop code.
#pragma once

#include <cstdint>
#include <string_view>
#include <vector>

#include "skein/tello/sdk.hpp"

namespace skein::tello {

struct SweepParams {
  double rate_hz = 200;                         // datagrams per second, all addresses together
  std::int64_t min_gap_ns = 120'000'000;        // between two datagrams to one address
  std::int64_t reply_timeout_ns = 500'000'000;  // per datagram
  std::int64_t total_timeout_ns = 0;            // 0: none (each address ends by its own timeouts)
};

/// One drone that answered `command` with ok. Unknown figures stay -1 / "".
struct SweptDrone {
  std::uint32_t address = 0;  // host byte order (ipv4_text() prints it)
  char serial[kMaxSerial + 1] = {};
  int battery = -1;      // percent
  int sdk = -1;          // 20, 30; 13 = a plain Tello (unknown command: sdk?)
  int snr = -1;          // wifi?
  double reply_ms = -1;  // the `command` round trip
};

struct SweepCounters {
  std::uint64_t sent = 0, replies = 0, garbage = 0, unexpected = 0, timeouts = 0;
};

class SweepTransport {
 public:
  virtual ~SweepTransport() = default;
  virtual void send_to(std::uint32_t address, std::string_view datagram) = 0;
};

class Sweep {
 public:
  /// The addresses in sweep order (duplicates are swept once). Allocates.
  Sweep(const std::vector<std::uint32_t>& hosts, const SweepParams& params);

  /// Sends what is due, within the rate limits; drives the timeouts.
  void tick(std::int64_t now_ns, SweepTransport& tx) noexcept;
  /// A datagram from `address` to the sweeping socket. False when `address` is not swept (the
  /// caller may route it elsewhere).
  bool on_reply(std::uint32_t address, std::string_view bytes, std::int64_t now_ns) noexcept;
  /// True for an address in this sweep.
  bool covers(std::uint32_t address) const noexcept;

  bool done() const noexcept { return done_; }
  /// Every drone found so far (answered `command` ok), in address order.
  std::vector<SweptDrone> found() const;
  const SweepCounters& counters() const noexcept { return counters_; }

 private:
  enum class Step : std::uint8_t { command, sn, battery, sdk, wifi, finished };
  struct Host {
    std::uint32_t address = 0;
    Step step = Step::command;
    bool outstanding = false;
    bool ever_sent = false;
    bool answered = false;  // `command` ok: a drone
    std::int64_t sent = 0;  // last datagram to it
    SweptDrone drone;
  };
  Host* find(std::uint32_t address) noexcept;
  void answer(Host& h, const Reply& r, std::int64_t now) noexcept;
  void advance(Host& h) noexcept;

  SweepParams p_;
  std::vector<Host> hosts_;           // sorted by address
  std::vector<std::uint32_t> order_;  // indices into hosts_ in sweep order
  std::int64_t interval_ns_ = 5'000'000;
  std::int64_t next_send_ = 0;
  std::int64_t started_ = 0;
  bool started_set_ = false;
  bool done_ = false;
  SweepCounters counters_;
};

}  // namespace skein::tello
