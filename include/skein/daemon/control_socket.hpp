// The operator's door into skeind: a Unix stream socket speaking JSON lines (one request object
// per line, one reply object per line). skeinctl is its client.
//
// Threading: ControlSocket runs its OWN thread (an asio io_context inside), so a slow client or
// status provider never touches the Tello/mocap I/O or the loop. It is the only producer of the
// request ring and the only consumer of the reply ring; the loop is the other end of both.
//
// Requests (extra or wrong-typed fields are refused, naming the field):
//   {"cmd":"status"}                                        answered here from the provider
//   {"cmd":"status","drones":"uav2,uav7","offset":0,"limit":100}   the drones selected, paged
//                                                           (daemon/status.hpp StatusQuery)
//   {"cmd":"preflight"}                                     answered here from the preflight
//                                                           provider (daemon/preflight_report.hpp)
//   {"cmd":"start","formation":"v","trajectory":"circle"}   both optional (default from config)
//   {"cmd":"stop"}  {"cmd":"hold"}  {"cmd":"reload"}
//   {"cmd":"formation","name":"line"}  {"cmd":"trajectory","name":"figure8"}
//   {"cmd":"land"}  {"cmd":"land","drone":"uav2"}
//   {"cmd":"emergency","confirm":true}
// Replies: {"ok":true,"message":"..."} / {"ok":true,"status":{...}} (status.hpp) /
//          {"ok":true,"preflight":{...}} / {"ok":false,"error":"..."}.
// Every `start` is checked here first, when a preflight provider is given: a failing preflight
// refuses it before it reaches the loop, {"ok":false,"error":"preflight failed: <failures>",
// "preflight":{...}}; a null answer from the provider (the fleet is not on the ground) lets the
// loop decide.
// Flight commands become OpRequests on `to_loop` (full -> "busy"); the reply is sent when the
// OpReply with the same id comes back on `from_loop` (polled every poll_interval), or after
// reply_timeout (a `formation`: reply_timeout + core::kAckTimeout_s + 1 s, the wait for the
// follower daemons' acks of a switch across daemons) an error "control loop did not answer".
// `reload` first calls the reloader here (outside the loop); errors are replied and the running
// config kept; a valid config travels to the loop as OpRequest::new_config and every
// OpReply::release that comes back is deleted here. One request per connection is in flight at a
// time (the next line is read after the reply).
//
// Every refused line or connection is counted by reason (ControlCounters) and the counters are
// merged into the `status` reply's "counters" object here, so `skeinctl status` shows them.
//
// Access: SO_PEERCRED; allowed are uid 0, the daemon's own uid, and members (primary or
// supplementary group) of the configured group. Others get a "permission denied" reply and
// the connection is closed.
#pragma once

#include <sys/types.h>

#include <nlohmann/json.hpp>

#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "skein/core/enum_names.hpp"
#include "skein/daemon/protocol.hpp"
#include "skein/daemon/status.hpp"
#include "skein/rt/spsc_ring.hpp"

namespace skein::config {
struct Config;
}

namespace skein::daemon {

/// What the reloader hands back: a validated config, or the formatted errors (config kept).
struct ReloadOutcome {
  std::unique_ptr<config::Config> config;  // non-null on success
  std::string errors;                      // non-empty on failure
  ReloadOutcome();
  ReloadOutcome(ReloadOutcome&&) noexcept;
  ReloadOutcome& operator=(ReloadOutcome&&) noexcept;
  ~ReloadOutcome();
};

struct ControlSocketOptions {
  std::string path = "/run/skein/skeind.sock";
  std::string group;  // "" = root and the daemon's user only
  std::chrono::milliseconds reply_timeout{2000};
  std::chrono::milliseconds poll_interval{5};
  std::size_t max_line = 4096;   // longer request lines are refused and the connection closed
  std::size_t max_clients = 16;  // more are refused and closed, unless one can be evicted:
  // a full socket closes its longest-idle connection (no request in flight to the loop, no line
  // read and no reply written for at least evict_idle_after) to admit a new one, so idle floods
  // (or clients that never read their replies) cannot lock skeinctl out.
  std::chrono::milliseconds evict_idle_after{100};
};

/// The names of the loop's request kinds (in replies "start accepted" and the log). The
/// request parser reads the command names from here too. Control-loop safe (constexpr data).
inline constexpr core::EnumNames<OpKind, 9> kOpKindNames{{
    {OpKind::start, "start"},
    {OpKind::stop, "stop"},
    {OpKind::formation, "formation"},
    {OpKind::trajectory, "trajectory"},
    {OpKind::hold, "hold"},
    {OpKind::land, "land"},
    {OpKind::emergency, "emergency"},
    {OpKind::reload, "reload"},
    {OpKind::identify, "identify"},
}};
static_assert(core::covers(kOpKindNames, OpKind::identify) && core::names_unique(kOpKindNames));

/// Why requests and connections were refused (each event counted once). Any thread may read
/// them (ControlSocket::counters()); the `status` reply carries them as control_<name>.
enum class ControlCounter : std::uint8_t {
  requests,           // complete lines received (all kinds)
  malformed_json,     // the line is not JSON (random bytes, a cut-off object)
  unknown_cmd,        // a JSON object whose "cmd" is no known command
  bad_request,        // empty line, not an object, missing/extra/wrong field
  line_too_long,      // longer than max_line: refused, connection closed
  too_many_clients,   // refused at max_clients with nobody to evict
  evicted_idle,       // idle connections closed to admit a new one
  permission_denied,  // SO_PEERCRED check failed
  busy,               // the loop's request ring was full
  loop_timeouts,      // the loop did not answer within reply_timeout
};
inline constexpr std::size_t kControlCounterCount = 10;
/// The counters' names, in the order the status reply lists them (pinned by the tests).
inline constexpr core::EnumNames<ControlCounter, kControlCounterCount> kControlCounterNames{{
    {ControlCounter::requests, "requests"},
    {ControlCounter::malformed_json, "malformed_json"},
    {ControlCounter::unknown_cmd, "unknown_cmd"},
    {ControlCounter::bad_request, "bad_request"},
    {ControlCounter::line_too_long, "line_too_long"},
    {ControlCounter::too_many_clients, "too_many_clients"},
    {ControlCounter::evicted_idle, "evicted_idle"},
    {ControlCounter::permission_denied, "permission_denied"},
    {ControlCounter::busy, "busy"},
    {ControlCounter::loop_timeouts, "loop_timeouts"},
}};
static_assert(core::covers(kControlCounterNames, ControlCounter::loop_timeouts) &&
              core::names_unique(kControlCounterNames));

/// A snapshot of the counters, indexed by ControlCounter. Control-loop safe (plain array).
struct ControlCounters {
  std::array<std::uint64_t, kControlCounterCount> value{};
  std::uint64_t operator[](ControlCounter c) const noexcept {
    return value[static_cast<std::size_t>(c)];
  }
  std::uint64_t& operator[](ControlCounter c) noexcept {
    return value[static_cast<std::size_t>(c)];
  }
};

/// (name, value) pairs of `c` as the status reply lists them ("control_malformed_json", ...),
/// without `requests` (not a drop). Not control-loop safe (allocates).
std::vector<std::pair<std::string, std::uint64_t>> counter_list(const ControlCounters& c);

using StatusProvider = std::function<nlohmann::json()>;
/// The preflight object (daemon/preflight_report.hpp). `for_start`: what a start decides on
/// (FlightStack::preflight_settled; may block up to preflight.settle_s), or null when no
/// preflight applies now (the fleet is not on the ground: the loop refuses or accepts).
using PreflightProvider = std::function<nlohmann::json(bool for_start)>;
using Reloader = std::function<ReloadOutcome()>;
/// `{"cmd":"lab_scan","subnets":[CIDR...]}` (skeinctl lab scan while skeind holds the command
/// port): starts a sweep and returns at once; `done` is called later, on any thread, with the
/// reply object ({"ok":true,"drones":[...]} or an error reply's fields). The socket answers the
/// client then, without blocking its other clients meanwhile.
using LabScanner =
    std::function<void(std::vector<std::string> subnets, std::function<void(nlohmann::json)> done)>;

// ---- pure parts (tested without sockets) ------------------------------------------------

/// A request line, checked. `status`, `preflight` and `reload` are handled by the socket side; the
/// others carry the OpRequest for the loop (id not yet set).
struct ParsedRequest {
  enum class Kind { status, preflight, reload, op } kind = Kind::op;
  OpRequest op;
  StatusQuery status;  // Kind::status: which drones (empty: all)
};
/// Why parse_request refused a line (for the counters above).
enum class RequestError { none, malformed_json, unknown_cmd, bad_request };
/// Either the request or an error message naming what is wrong; `why` (if given) gets the class
/// of the error (none on success). Never throws.
std::variant<ParsedRequest, std::string> parse_request(std::string_view line,
                                                       RequestError* why = nullptr);

/// The access rule above. `group` is the configured group's gid, if any.
bool peer_allowed(uid_t uid, gid_t primary_gid, std::span<const gid_t> supplementary,
                  uid_t daemon_uid, std::optional<gid_t> group) noexcept;

/// The supplementary groups of `uid` (getgrouplist over its passwd name; in the static build
/// the same answer from /etc/passwd and /etc/group, account_files.hpp); empty when unknown.
std::vector<gid_t> groups_of(uid_t uid, gid_t primary_gid);

/// One reply line (no trailing newline), invalid UTF-8 replaced.
std::string ok_reply(std::string_view message);
std::string error_reply(std::string_view error);

// ---- the socket -----------------------------------------------------------------------------

class ControlSocket {
 public:
  /// Nothing is opened until start(). The rings must outlive the socket. Without a preflight
  /// provider `preflight` is refused and `start` goes to the loop unchecked.
  ControlSocket(ControlSocketOptions options, rt::SpscRing<OpRequest>& to_loop,
                rt::SpscRing<OpReply>& from_loop, StatusProvider status, Reloader reloader,
                PreflightProvider preflight = {});
  ~ControlSocket();  // stop()
  ControlSocket(const ControlSocket&) = delete;
  ControlSocket& operator=(const ControlSocket&) = delete;

  /// Enables lab_scan (before start()).
  void set_lab_scanner(LabScanner scanner);
  /// Creates the parent directory if missing, removes a stale socket file (refuses if another
  /// process still listens there), binds, chmod 0660, chgrp to the group, starts the thread.
  /// Throws std::runtime_error naming the path/group and the reason. Not control-loop safe.
  void start();
  /// Closes the listener and every connection, joins the thread, removes the socket file.
  void stop();
  /// The refusal counters so far. Any thread; lock-free. Not control-loop code.
  ControlCounters counters() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace skein::daemon
