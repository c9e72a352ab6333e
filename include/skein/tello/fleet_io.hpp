// The fleet's Tello I/O: ONE UDP command socket (local_ip:command_local_port) and ONE state
// socket (local_ip:state_port) for all drones, every datagram dispatched by SOURCE IP to
// that drone's Link; unknown sources dropped and counted. A REPLY counts for a drone only from
// its configured address ip:drone_port (the drone answers from the socket it was sent to); from
// the drone's IP on another port it is dropped as wrong_port. STATE is told apart by source IP
// only (../shared/reference/tello-sdk.md: the firmware's state source port is not documented, and
// a drone whose state were dropped could not be flown). Replies feed only
// Link::on_reply and state only Link::on_state, so a datagram on the wrong
// socket can never be read as the other kind. A boost::asio io_context runs on its own
// thread; a ~20 ms timer drives each Link's tick (timeouts, keepalive, handshake), and an eventfd
// lets the control loop wake it right after publishing rc (one rc per drone whose mailbox changed).
// Every datagram that one I/O event (a wake-up, a timer tick, a received datagram) makes the
// Links or the sweep send is queued and goes out at the event's end in one sendmmsg(2) per 1024
// (tello/send_batch.hpp): a tick's rc to N drones is one syscall, not N. The rc mailboxes are read
// only after the loop's notify() (never by the timer's pass, which would send part of a tick's
// rc early), the rc pass runs before other work once notified, and the ticked drones' Telemetry is
// published after the batch went out (issue #18).
//
// Thread crossings (latest-value or bounded, never a lock):
//   loop -> I/O : rc mailbox (rt::Seqlock per drone), action requests (rt::SpscRing), eventfd
//   I/O -> loop : Telemetry (rt::Seqlock per drone), Counters (rt::Seqlock)
// Exactly ONE thread (the control loop) may call set_rc/request/rc_ready/notify; any thread may
// read.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "skein/core/rc.hpp"
#include "skein/rt/realtime.hpp"
#include "skein/rt/seqlock.hpp"
#include "skein/rt/spsc_ring.hpp"
#include "skein/tello/link.hpp"
#include "skein/tello/options.hpp"
#include "skein/tello/sweep.hpp"

namespace skein::tello {

/// One rc stick command: the house's core::Rc (a right+, b forward+, c up+, d clockwise+,
/// -100..100) and whether to stream it; stream=false sends nothing (e.g. while landed).
struct RcCommand : core::Rc {
  bool stream = false;
};

/// Whether the drone at a drone's address is the one the config names by serial (issue 13).
enum class Identity : std::uint8_t {
  unchecked,   // no serial configured: nothing to check
  pending,     // a serial is configured; not yet known (sweep running, sn? not yet answered)
  ok,          // the drone reported the configured serial
  mismatch,    // the drone at the address reported another serial (or none): an error
  unresolved,  // a serial-only drone the discovery sweep did not find: it cannot take off
  duplicate,   // two addresses answered the configured serial: an error
};
std::string_view identity_name(Identity i) noexcept;

/// What the loop sees of one drone. Times are CLOCK_MONOTONIC ns (0: never).
struct Telemetry {
  LinkState link = LinkState::connecting;
  FlightStatus flight = FlightStatus::landed;
  bool sdk_mode = false;
  bool found_flying = false;  // seen airborne while believed landed
  bool has_state = false;     // at least one state datagram parsed
  int battery = -1;           // percent, -1 unknown
  int h_cm = 0, tof_cm = 0;
  int pitch_deg = 0, roll_deg = 0, yaw_deg = 0;
  int vgx = 0, vgy = 0, vgz = 0;  // raw state fields (undocumented unit; the sim sends dm/s)
  int templ_c = 0, temph_c = 0;
  std::int64_t last_state_ns = 0, last_reply_ns = 0;
  // When the current state stream began (Link::state_since_ns): quality.state_hz counts over
  // its window, a younger stream only over this much of it.
  std::int64_t state_since_ns = 0;
  ActionStatus action;  // the last requested action: seq, what, result, error text
  LinkQuality quality;  // state rate, replies lost, round trip (Link::quality at publish time)
  // Identity: the address the drone is reached at ("" while a serial-only drone is unresolved),
  // the serial it reported to sn? ("" unknown), sdk? (20, 30; 13 plain Tello; -1 unknown),
  // wifi? SNR (-1 unknown) and the verdict against the configured serial.
  char address[16] = {};
  char serial[kMaxSerial + 1] = {};
  int sdk_version = -1;
  int wifi_snr = -1;
  Identity identity = Identity::unchecked;
};

/// One line saying what is wrong with a drone's identity and what to do, or nullptr when there is
/// nothing wrong (unchecked, ok; pending says it is not yet known). Static text. Control-loop safe.
const char* identity_problem(const Telemetry& t) noexcept;

/// The verdict for a drone whose link is at `address` ("" none), from the configured serial, the
/// serial the link reported and whether its identity queries are done. Control-loop safe.
Identity identity_verdict(std::string_view configured, std::string_view reported,
                          bool queries_done) noexcept;

/// The longest datagram FleetIo accepts (a state string is ~160 B, a reply a few bytes); the
/// receive buffers are one byte larger, so a longer datagram is seen (truncated) and dropped.
inline constexpr std::size_t kMaxDatagram = 2047;

/// Every received datagram (rx) lands in exactly one of: oversize, dropped_unknown_source,
/// wrong_port, empty, garbage_replies, bad_state, stale_replies, or was used (checked in order).
struct Counters {
  std::uint64_t dropped_unknown_source = 0;  // datagrams from addresses that are no drone
  std::uint64_t wrong_port = 0;              // a reply from a drone's IP, not its drone_port
  std::uint64_t oversize = 0;         // longer than kMaxDatagram (dropped before any parsing)
  std::uint64_t empty = 0;            // zero-length datagrams (dropped before any parsing)
  std::uint64_t garbage = 0;          // garbage_replies + bad_state
  std::uint64_t garbage_replies = 0;  // command-socket datagrams that are no valid reply
  std::uint64_t bad_state = 0;        // state-socket datagrams that do not parse
  std::uint64_t stale_replies = 0;
  std::uint64_t timeouts = 0;
  std::uint64_t tx = 0;
  std::uint64_t rx = 0;
  std::uint64_t dropped_requests = 0;  // request() refused: ring full or bad drone index
  std::uint64_t send_errors = 0;
  std::uint64_t send_syscalls =
      0;  // sendmmsg calls: one per I/O event that sent (tello/send_batch)
  // Replies from non-drone sources that went to the active discovery sweep (not in
  // dropped_unknown_source), and the sweeps run.
  std::uint64_t sweep_replies = 0;
  std::uint64_t sweeps = 0;
};

/// Told on the I/O thread after each rc pass that followed a notify(): the tick's rc batch went
/// out (one or more sendmmsg) and the ticked drones' Telemetry is published (issue 15: the DDS
/// bridge writes the leader share then, off the frame -> rc chain). rc_sent() must be short and
/// must not wait for anything slow (it runs on the I/O thread, SCHED_FIFO when the loop is, after
/// the tick's batch and Telemetry; the bridge's sets a Cyclone guard condition: a mutex held for
/// microseconds and a futex wake); it must not call back into FleetIo.
struct RcSentHook {
  virtual void rc_sent() noexcept = 0;

 protected:
  ~RcSentHook() = default;
};

/// Discovery (issue 13): a drone with a serial and no ip starts unresolved (Identity::pending
/// while a sweep runs, then unresolved / duplicate / its address). At start() FleetIo sweeps
/// tello.discovery (tello/sweep.hpp) from its own command socket; replies from non-drone sources
/// go to the active sweep. Addresses of drones whose Link is linked are never swept (their
/// replies belong to their Link). A serial found at one address gives that drone the address
/// (a new one after a DHCP move: its Link starts afresh there); at two: duplicate; at none:
/// unresolved (it cannot take off). Again on rediscover(), and every discovery_interval_s while a
/// serial-only drone is unresolved or lost on the ground. Drones with an ip keep it; their Link's
/// sn? answer decides ok / mismatch.
class FleetIo {
 public:
  /// `drones[i].ip` must be an IPv4 address, or "" with a serial (resolved by discovery; throws
  /// std::invalid_argument naming the drone otherwise, or for a duplicate address). Allocates;
  /// not control-loop code.
  FleetIo(std::vector<DroneAddress> drones, const FleetOptions& options);
  ~FleetIo();
  FleetIo(const FleetIo&) = delete;
  FleetIo& operator=(const FleetIo&) = delete;

  /// Binds both sockets (throws std::runtime_error naming the address on failure) and starts the
  /// I/O thread. Never call from the control loop.
  void start();
  /// Stops and joins the I/O thread; idempotent. Never call from the control loop.
  void stop();
  /// Pins the I/O thread (named "skein-io") to CPU `cpu` (rt::pin_to_cpu; the config's io.cpu),
  /// after start(). 0 or the error number (ESRCH when it is not running). Never call from the
  /// control loop.
  int pin_thread(int cpu) noexcept;
  /// Puts the I/O thread at SCHED_FIFO `priority` (rt::set_fifo), after start(): skeind does so
  /// when loop.sched_fifo is on (rt::chain_priorities). The thread blocks in epoll between
  /// events; its work is bounded by what arrives and the 20 ms timer. 0 or the error number
  /// (ESRCH when it is not running). Never call from the control loop.
  int set_fifo(int priority) noexcept;
  /// The I/O thread's nice value (rt::set_nice; loop.nice, for the frame -> rc chain under
  /// SCHED_OTHER), after start(). 0 or the error number (ESRCH when it is not running). Never
  /// call from the control loop.
  int set_nice(int nice) noexcept;

  std::size_t size() const noexcept { return drones_.size(); }

  /// Latest-value rc mailbox. Control-loop safe. Out-of-range drone: ignored.
  void set_rc(std::size_t drone, const RcCommand& rc) noexcept;
  /// Queues an action for the I/O thread. Control-loop safe. False if the ring is full, the drone
  /// index is out of range or the action is none (counted in dropped_requests).
  bool request(std::size_t drone, Action action, std::uint32_t seq) noexcept;
  /// Latest telemetry of one drone (default-constructed for a bad index). Control-loop safe.
  Telemetry telemetry(std::size_t drone) const noexcept;
  /// Wakes the I/O thread (eventfd write, non-blocking) so rc goes out now. Control-loop safe.
  /// The rc batch goes first: an I/O thread busy with received datagrams or the 20 ms timer's
  /// pass over every drone sees the flag notify() sets and sends the tick's rc (one sendmmsg
  /// per 1024) before it goes on, not after.
  /// `tick_ns` is the tick's wake-up (CLOCK_MONOTONIC; the loop's), returned by
  /// rc_sent_tick_ns() once this notify's rc batch is out.
  void notify(std::int64_t tick_ns = 0) noexcept;
  /// Part of a tick (issue #18, pipelining): the mailboxes of drones [0, upto) hold this tick's
  /// rc, the rest are still being computed. Wakes the I/O thread (eventfd write), which sends
  /// the changed rc of drones below `upto` (one sendmmsg) while the loop computes the rest; the
  /// others wait for a later rc_ready() or the tick's notify(), which still ends every tick
  /// (rc_sent_tick_ns() and the hook are told only after it). The wire order stays the drones'
  /// order: a pass never reads a mailbox at or above the `upto` it read. Control-loop safe.
  void rc_ready(std::size_t upto) noexcept;
  /// The `tick_ns` of the latest notify() whose rc pass has sent its batch (0: none yet): a tick
  /// that woke at t has its rc out when rc_sent_tick_ns() >= t. Any thread; lock-free.
  /// Control-loop safe.
  std::int64_t rc_sent_tick_ns() const noexcept;
  /// Installs (or, nullptr, removes) the hook told after each rc pass (RcSentHook). Any thread
  /// but the I/O thread, any time; removing it returns once the I/O thread is out of it (so the
  /// hook may be destroyed then). Not control-loop safe (the removal waits).
  void set_rc_sent_hook(RcSentHook* hook) noexcept;
  /// Control-loop safe (published by the I/O thread every tick, ~20 ms).
  Counters counters() const noexcept;

  /// Sweeps tello.discovery again soon (skeind's reload). Thread-safe; never the control loop.
  void rediscover();
  /// `skeinctl lab scan` through skeind: sweeps `hosts` (skipping linked drones' addresses) and
  /// calls `done` ON THE I/O THREAD with what answered merged with the linked drones in `hosts`
  /// (their own serial, battery, sdk, snr, round trip). One at a time after any running sweep.
  /// Thread-safe; never the control loop. False when FleetIo is not started.
  bool scan(std::vector<std::uint32_t> hosts, std::function<void(std::vector<SweptDrone>)> done);

 private:
  struct Impl;
  struct Request {
    std::uint32_t drone = 0;
    Action action = Action::none;
    std::uint32_t seq = 0;
  };
  struct Slot {  // per drone, the thread-crossing cells
    rt::Seqlock<RcCommand> rc;
    rt::Seqlock<Telemetry> telemetry;
  };

  std::vector<DroneAddress> drones_;
  FleetOptions cfg_;
  std::unique_ptr<Slot[]> slots_;
  rt::SpscRing<Request> requests_;
  rt::Seqlock<Counters> counters_;
  std::atomic<std::uint64_t> dropped_requests_{0};
  std::atomic<bool> rc_due_{false};           // set by notify(); the I/O thread's rc pass clears it
  std::atomic<std::size_t> rc_ready_{0};      // rc_ready()'s upto (notify(): every drone)
  std::atomic<std::int64_t> notified_ns_{0};  // the latest notify()'s tick_ns
  std::atomic<std::int64_t> rc_sent_ns_{0};   // the notified tick_ns whose rc pass sent
  std::atomic<RcSentHook*> hook_{nullptr};
  std::atomic<bool> hook_busy_{false};  // the I/O thread is inside hook_->rc_sent()
  int event_fd_ = -1;
  std::unique_ptr<Impl> impl_;
  std::thread thread_;
  rt::ThreadId tid_;  // the I/O thread's kernel id (published by the thread itself)
  // rediscover()/scan() -> I/O thread (rare; a mutex, never touched by the control loop).
  std::mutex discover_mu_;
  bool rediscover_ = false;
  std::vector<std::pair<std::vector<std::uint32_t>, std::function<void(std::vector<SweptDrone>)>>>
      scans_;
};

}  // namespace skein::tello
