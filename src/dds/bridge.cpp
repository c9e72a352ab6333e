// The DDS bridge's thread and entities (see bridge.hpp).
#include "skein/dds/bridge.hpp"

#include <dds/dds.h>
#include <spdlog/spdlog.h>
#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <stdexcept>

#include "skein/core/trajectory.hpp"
#include "skein/dds/messages.hpp"
#include "skein/dds/names.hpp"
#include "skein/dds/publish_phase.hpp"
#include "skein/rt/clock.hpp"
#include "skein/rt/realtime.hpp"
#include "skein/rt/threads.hpp"

namespace skein::dds {

namespace {

constexpr std::int64_t kStatusPeriodNs = 100'000'000;     // status at 10 Hz at most
constexpr std::int64_t kBatteryPeriodNs = 1'000'000'000;  // battery at 1 Hz (the Tello: 10 Hz)
constexpr int kBridgeNice = 5;  // the bridge thread's nice (the loop's chain: 0 or SCHED_FIFO)

dds_entity_t check(dds_entity_t e, const char* what) {
  if (e < 0) throw std::runtime_error(std::string("dds: ") + what + ": " + dds_strretcode(e));
  return e;
}

std::int64_t realtime_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// Cyclone's own threads (gc, dq.builtins, dq.user, tev, recv, lease, ...: cyclone_thread_name)
// among those started since `before` at the bridge thread's nice (issue 15). At nice 0 they weigh
// as much as the frame -> rc chain's SCHED_OTHER threads; the gc thread is woken by the bridge's
// writes (about 4 times a tick, /proc/<pid>/task/*/schedstat) and, at nice 0, preempted the
// nice-5 bridge thread at each wake-up (a perf sched trace: bridge -> gc -> bridge -> gc ->
// bridge right after each tick's rc batch). Cyclone's own Domain/Threads/Thread/Scheduling
// cannot say this (its timeshare class takes no nice on Linux). By name: a thread Cyclone just
// started carries the process's name until it first runs and names itself (a pass right after
// dds_create_participant found `recv` still named skein-bench, and a daemon thread can be
// unnamed as well), so this runs at the constructor's end and once more a second into run().
// A refusal is said once. Returns how many threads it set. Not control-loop safe (reads /proc).
int cyclone_threads_nice(const std::vector<long>& before, bool warn) {
  int set = 0, refused = 0;
  for (const long tid : rt::added_threads(before, rt::thread_ids())) {
    if (!cyclone_thread_name(rt::thread_name(tid)) || rt::get_nice(tid) == kBridgeNice) continue;
    if (rt::set_nice(tid, kBridgeNice) == 0)
      ++set;
    else
      ++refused;
  }
  if (refused > 0 && warn)
    spdlog::warn("dds: {} of Cyclone's threads stay at their nice (setpriority refused)", refused);
  return set;
}

}  // namespace

struct Bridge::Dds {
  dds_entity_t domain = 0;  // 0: not created by us (Cyclone's default from CYCLONEDDS_URI)
  dds_entity_t participant = 0;
  std::vector<dds_entity_t> pose, setpoint, battery;  // per drone
  dds_entity_t tf = 0, status = 0, reference = 0, waitset = 0, read_cond = 0;
  dds_entity_t share = 0, share_reader = 0, share_cond = 0;  // the leader share (one of them)
  dds_entity_t path = 0, path_cond = 0;                      // the leader's Path reader
  core::ReferencePath path_scratch;                          // path_from's output
  dds_entity_t follower = 0, follower_reader = 0, follower_cond = 0;  // follower states
  // The leader share after the tick's rc (publish_phase.hpp, share_due): a guard condition on
  // the waitset that FleetIo's I/O thread triggers after each rc pass (tello::RcSentHook).
  struct RcSent final : tello::RcSentHook {
    dds_entity_t guard = 0;
    void rc_sent() noexcept override { dds_set_guardcondition(guard, true); }
  } rc_sent;
  std::vector<SwitchPathMsg> paths;       // the share's switch paths
  std::vector<FollowerDroneMsg> fdrones;  // the follower state's drones
  std::vector<FollowerDroneMsg> own;      // the share's own followers (a leader's daemon's)
  core::FollowerSample own_state;         // their source (the loop's follower state)
  // Message storage reused every cycle (the bridge thread may allocate; it rarely needs to).
  std::vector<TransformStamped> transforms;
  std::vector<DroneStatusMsg> drones;
  std::vector<daemon::DroneRecord> records;

  ~Dds() {
    if (participant > 0) dds_delete(participant);  // its children with it
    if (domain > 0) dds_delete(domain);
  }

  dds_entity_t topic(const dds_topic_descriptor_t* desc, const std::string& ros_topic) {
    const std::string name = dds_topic(ros_topic);
    return check(dds_create_topic(participant, desc, name.c_str(), nullptr, nullptr),
                 ("create topic " + name).c_str());
  }
  dds_entity_t writer(const dds_topic_descriptor_t* desc, const std::string& ros_topic) {
    dds_qos_t* q = dds_create_qos();
    dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(10));
    dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
    const dds_entity_t w = dds_create_writer(participant, topic(desc, ros_topic), q, nullptr);
    dds_delete_qos(q);
    return check(w, ("create writer " + ros_topic).c_str());
  }
};

Bridge::Bridge(daemon::FlightStack& stack)
    : stack_(stack),
      opt_(stack.config().dds),
      names_(stack.names()),
      loop_period_ns_(static_cast<std::int64_t>(1e9 / stack.config().loop.rate_hz)),
      dds_(std::make_unique<Dds>()),
      last_capture_(stack.size(), 0) {
  Dds& d = *dds_;
  const std::string cfg = cyclone_config(opt_, std::getenv("CYCLONEDDS_URI"));
  const auto domain = static_cast<dds_domainid_t>(opt_.domain);
  // Cyclone logs its reason on stderr; the usual ones are said here.
  threads_before_ = rt::thread_ids();
  d.domain = check(dds_create_domain(domain, cfg.c_str()),
                   "create domain (an interface that does not exist, a bad peer address, or "
                   "sockets the sandbox refuses: Cyclone's own message is on stderr above)");
  d.participant = check(dds_create_participant(domain, nullptr, nullptr), "create participant");
  for (const std::string& n : names_) {
    d.pose.push_back(
        d.writer(&geometry_msgs_msg_dds__PoseStamped__desc, drone_topic(opt_.ns, n, "pose")));
    d.setpoint.push_back(
        d.writer(&geometry_msgs_msg_dds__PoseStamped__desc, drone_topic(opt_.ns, n, "setpoint")));
    d.battery.push_back(
        d.writer(&sensor_msgs_msg_dds__BatteryState__desc, drone_topic(opt_.ns, n, "battery")));
  }
  d.tf = d.writer(&tf2_msgs_msg_dds__TFMessage__desc, kTfTopic);
  d.status = d.writer(&skein_msgs_msg_dds__FleetStatus__desc, fleet_topic(opt_.ns, "status"));
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
  d.reference = dds_create_reader(
      d.participant,
      d.topic(&geometry_msgs_msg_dds__PoseStamped__desc, fleet_topic(opt_.ns, "leader/reference")),
      q, nullptr);
  dds_delete_qos(q);
  check(d.reference, "create reader leader/reference");
  d.waitset = check(dds_create_waitset(d.participant), "create waitset");
  d.read_cond = check(dds_create_readcondition(d.reference, DDS_ANY_STATE), "read condition");
  check(dds_waitset_attach(d.waitset, d.read_cond, d.reference), "waitset attach");
  dds_qos_t* pq = dds_create_qos();
  dds_qset_reliability(pq, DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_history(pq, DDS_HISTORY_KEEP_LAST, 1);
  d.path = dds_create_reader(
      d.participant, d.topic(&nav_msgs_msg_dds__Path__desc, fleet_topic(opt_.ns, "leader/path")),
      pq, nullptr);
  dds_delete_qos(pq);
  check(d.path, "create reader leader/path");
  d.path_cond = check(dds_create_readcondition(d.path, DDS_ANY_STATE), "read condition");
  check(dds_waitset_attach(d.waitset, d.path_cond, d.path), "waitset attach");
  const std::string share_topic = fleet_topic(opt_.ns, "leader/share");
  if (opt_.remote_leader.empty()) {
    leader_ = stack.config().drone_index(stack.config().leader);
    d.share = d.writer(&skein_msgs_msg_dds__LeaderShare__desc, share_topic);
  } else {  // best-effort, keep-last 1: the latest share is the one that matters
    dds_qos_t* sq = dds_create_qos();
    dds_qset_reliability(sq, DDS_RELIABILITY_BEST_EFFORT, 0);
    dds_qset_history(sq, DDS_HISTORY_KEEP_LAST, 1);
    d.share_reader = dds_create_reader(
        d.participant, d.topic(&skein_msgs_msg_dds__LeaderShare__desc, share_topic), sq, nullptr);
    dds_delete_qos(sq);
    check(d.share_reader, "create reader leader/share");
    d.share_cond = check(dds_create_readcondition(d.share_reader, DDS_ANY_STATE), "read condition");
    check(dds_waitset_attach(d.waitset, d.share_cond, d.share_reader), "waitset attach");
    spdlog::info("dds: following remote leader {} on {}", opt_.remote_leader, share_topic);
  }
  const std::string follower_topic = fleet_topic(opt_.ns, "follower/state");
  if (!opt_.remote_leader.empty()) {
    d.follower = d.writer(&skein_msgs_msg_dds__FollowerState__desc, follower_topic);
  } else if (!opt_.follower_daemons.empty()) {
    // FollowerState_ is keyless (what ROS's rmw matches), so every follower daemon writes the
    // one instance: keep-last kFollowerStateDepth (several samples per follower daemon), all
    // taken each cycle, so one daemon's state does not overwrite another's before it is read.
    dds_qos_t* fq = dds_create_qos();
    dds_qset_reliability(fq, DDS_RELIABILITY_BEST_EFFORT, 0);
    dds_qset_history(fq, DDS_HISTORY_KEEP_LAST, static_cast<std::int32_t>(kFollowerStateDepth));
    d.follower_reader = dds_create_reader(
        d.participant, d.topic(&skein_msgs_msg_dds__FollowerState__desc, follower_topic), fq,
        nullptr);
    dds_delete_qos(fq);
    check(d.follower_reader, "create reader follower/state");
    d.follower_cond =
        check(dds_create_readcondition(d.follower_reader, DDS_ANY_STATE), "read condition");
    check(dds_waitset_attach(d.waitset, d.follower_cond, d.follower_reader), "waitset attach");
  }
  if (d.share > 0 && leader_ >= 0) {
    d.rc_sent.guard = check(dds_create_guardcondition(d.participant), "create guard condition");
    check(dds_waitset_attach(d.waitset, d.rc_sent.guard, d.rc_sent.guard), "waitset attach");
    stack_.fleet().set_rc_sent_hook(&d.rc_sent);
  }
  d.transforms.assign(names_.size(), TransformStamped{});
  d.drones.assign(names_.size(), DroneStatusMsg{});
  d.records.assign(names_.size(), daemon::DroneRecord{});
  spdlog::info(
      "dds: domain {}, namespace {}, {} drones, publishing every {:.1f} ms{}", opt_.domain, opt_.ns,
      names_.size(), static_cast<double>(loop_period_ns_ * opt_.publish_divisor) * 1e-6,
      opt_.peers.empty() && opt_.interface.empty() ? "" : " (interface/peers from the config)");
  cyclone_threads_nice(threads_before_, true);
  thread_ = std::thread([this] { run(); });
  rt::set_thread_name(thread_.native_handle(), "skein-dds");  // skein-bench reports its CPU
}

// The thread stopped, then Cyclone's entities deleted under a deadline: dds_delete joins
// Cyclone's receive threads, and one blocked for good (a receive thread waiting for a packet a
// firewall drops, with a lab's MultipleReceiveThreads) would keep skeind from exiting and
// systemd from restarting it. skeind tears the bridge down last (the drones down, the flight log
// closed), so past kTeardownTimeout_s nothing is left to lose: the process exits (status 0: the
// stop did everything a stop must), saying so.
Bridge::~Bridge() {
  stop_.store(true, std::memory_order_release);
  if (dds_ && dds_->rc_sent.guard > 0) stack_.fleet().set_rc_sent_hook(nullptr);  // waits it out
  if (dds_ && dds_->waitset > 0) dds_waitset_set_trigger(dds_->waitset, true);
  if (thread_.joinable()) thread_.join();
  std::mutex m;
  std::condition_variable cv;
  bool done = false;
  std::thread watchdog([&] {
    std::unique_lock lk(m);
    const auto limit = std::chrono::duration<double>(kTeardownTimeout_s);
    if (cv.wait_for(lk, limit, [&] { return done; })) return;
    spdlog::error(
        "dds: the DDS teardown (dds_delete) has not returned after {:.0f} s (Cyclone's receive "
        "thread waits for a packet that does not come: a DDS traffic cut?): exiting without it",
        kTeardownTimeout_s);
    spdlog::default_logger()->flush();
    std::_Exit(0);
  });
  dds_.reset();
  {
    const std::lock_guard lk(m);
    done = true;
  }
  cv.notify_one();
  watchdog.join();
}

BridgeStats Bridge::stats() const noexcept {
  return {cycles_.load(),           references_.load(),      rejected_.load(),
          shares_.load(),           shares_rejected_.load(), paths_.load(),
          paths_rejected_.load(),   follower_states_.load(), follower_states_rejected_.load(),
          switches_dropped_.load(), shares_mid_gap_.load()};
}

// Publishes half a loop period after a tick (dds/publish_phase.hpp: in the loop's idle gap, not
// beside its frame -> rc chain), at nice kBridgeNice; between publishes it waits on the readers.
// A daemon with its own leader writes the leader share earlier: right after the tick's rc batch
// went out (share_due; the I/O thread's RcSentHook wakes the waitset), at mid-gap only when
// that did not happen by then.
void Bridge::run() noexcept {
  // A lower CFS weight than the frame -> rc chain's threads (nice 0, or SCHED_FIFO): under
  // SCHED_OTHER a waking receiver, loop or asio thread preempts the bridge sooner. Its own thread
  // only (the tid); a refusal (e.g. a seccomp sandbox) leaves it at nice 0, said once.
  if (::setpriority(PRIO_PROCESS, static_cast<id_t>(::gettid()), kBridgeNice) != 0)
    spdlog::warn("dds: the bridge thread stays at nice 0 (setpriority: {})", std::strerror(errno));
  std::int64_t next = rt::mono_ns();
  const std::int64_t renice_at = next + 1'000'000'000;  // Cyclone's late threads (see above)
  bool reniced = false;
  while (!stop_.load(std::memory_order_acquire)) {
    std::int64_t now = rt::mono_ns();
    if (!reniced && now >= renice_at) {
      reniced = true;
      if (const int n = cyclone_threads_nice(threads_before_, false); n > 0)
        spdlog::info("dds: {} of Cyclone's threads started late, at nice {} now", n, kBridgeNice);
    }
    ShareDue due = ShareDue::wait;
    try {
      if (dds_->rc_sent.guard > 0) due = share_after_rc();
      if (now >= next) {
        publish();
        next = next_publish_ns(last_tick_ns_, last_tick_ != 0, rt::mono_ns(), loop_period_ns_,
                               opt_.publish_divisor);
      }
    } catch (const std::exception& e) {  // std::bad_alloc: skip the cycle
      spdlog::error("dds: publish: {}", e.what());
    }
    now = rt::mono_ns();
    const std::int64_t wake = next_wake_ns(next, due, now);
    dds_waitset_wait(dds_->waitset, nullptr, 0, wake > now ? wake - now : 0);
    take_references();
    take_paths();
    if (dds_->share_reader > 0) take_shares();
    if (dds_->follower_reader > 0) take_follower_states();
  }
}

void Bridge::take_shares() {
  Dds& d = *dds_;
  constexpr std::size_t kMax = 8;
  void* samples[kMax] = {};
  dds_sample_info_t infos[kMax];
  const dds_return_t n = dds_take(d.share_reader, samples, infos, kMax, kMax);
  if (n <= 0) return;
  const std::int64_t rx = rt::mono_ns();
  for (dds_return_t k = 0; k < n; ++k) {  // in order: the last valid one is the latest
    if (!infos[k].valid_data) continue;
    std::string why, switch_why;
    const auto r = remote_leader_from(*static_cast<const LeaderShareMsg*>(samples[k]),
                                      opt_.remote_leader, rx, why, &switch_why);
    if (!r) {
      if (shares_rejected_.fetch_add(1) % 100 == 0)
        spdlog::warn("dds: leader share refused: {} ({} so far)", why, shares_rejected_.load());
      continue;
    }
    if (!switch_why.empty() && switches_dropped_.fetch_add(1) % 100 == 0)
      spdlog::warn("dds: the leader share's switch dropped (the share kept): {} ({} so far)",
                   switch_why, switches_dropped_.load());
    stack_.remote_leader().store(*r);
    shares_.fetch_add(1, std::memory_order_relaxed);
  }
  dds_return_loan(d.share_reader, samples, n);
}

// The follower daemons' states, all the reader holds (kFollowerStateDepth): each into its listed
// daemon's seqlock, in order (the last one of a daemon is its latest); an unlisted one refused.
void Bridge::take_follower_states() {
  Dds& d = *dds_;
  constexpr std::size_t kMax = kFollowerStateDepth;
  void* samples[kMax] = {};
  dds_sample_info_t infos[kMax];
  const dds_return_t n = dds_take(d.follower_reader, samples, infos, kMax, kMax);
  if (n <= 0) return;
  const std::int64_t rx = rt::mono_ns();
  for (dds_return_t k = 0; k < n; ++k) {
    if (!infos[k].valid_data) continue;
    std::string why;
    const auto f = follower_state_from(*static_cast<const FollowerStateMsg*>(samples[k]), rx, why);
    std::size_t at = opt_.follower_daemons.size();
    if (f)
      for (std::size_t i = 0; i < opt_.follower_daemons.size(); ++i)
        if (opt_.follower_daemons[i] == f->daemon_id) at = i;
    if (f && at == opt_.follower_daemons.size())
      why = std::string("daemon '") + f->daemon_id + "' is not in dds.follower_daemons";
    if (!f || at >= core::kMaxFollowerDaemons) {
      if (follower_states_rejected_.fetch_add(1) % 100 == 0)
        spdlog::warn("dds: follower state refused: {} ({} so far)", why,
                     follower_states_rejected_.load());
      continue;
    }
    stack_.follower(at).store(*f);
    follower_states_.fetch_add(1, std::memory_order_relaxed);
  }
  dds_return_loan(d.follower_reader, samples, n);
}

// A follower daemon's state: the loop's view of its drones and its ack.
void Bridge::publish_follower_state(std::int64_t mono, std::int64_t offset) {
  const core::FollowerSample f = stack_.follower_state().load();
  if (f.daemon_id[0] == '\0') return;  // the loop has not filled it yet
  FollowerStateMsg m{};
  // Stamped and aged from the loop's tick (f.tick_ns), not this publish cycle's time.
  const std::int64_t tick = f.tick_ns != 0 ? f.tick_ns : mono;
  fill_follower_state(m, f, dds_->fdrones, tick, rt::mono_ns(), offset);
  m.seq = ++follower_seq_;
  dds_write(dds_->follower, &m);
  follower_states_.fetch_add(1, std::memory_order_relaxed);
}

// The leader share once the tick's rc is out (share_due): clears the guard, writes the share
// of the latest published tick when it is due. ShareDue::poll: look again soon.
ShareDue Bridge::share_after_rc() {
  bool triggered = false;
  dds_take_guardcondition(dds_->rc_sent.guard, &triggered);
  const daemon::FleetView fleet = stack_.status().fleet();
  const ShareDue due = share_due(fleet.tick_ns, shared_tick_ns_, stack_.fleet().rc_sent_tick_ns());
  if (due != ShareDue::now) return due;
  shared_tick_ns_ = fleet.tick_ns;
  const std::int64_t mono = rt::mono_ns();
  publish_share(fleet, stack_.status().drone(static_cast<std::size_t>(leader_)), mono,
                realtime_ns() - mono);
  return ShareDue::wait;
}

// The leader share: the leader's latest mocap sample (once per sample), its record, the fleet,
// and the trajectory's acceleration while the fleet flies it (the followers' feed-forward);
// its own followers (leader frame: where, slot); with follower daemons listed, the switch
// across daemons.
void Bridge::publish_share(const daemon::FleetView& fleet, const daemon::DroneRecord& record,
                           std::int64_t mono, std::int64_t offset) {
  const auto li = static_cast<std::size_t>(leader_);
  ShareSource src;
  src.pose = stack_.poses().read(li);
  const std::int64_t capture = src.pose.capture_ns != 0 ? src.pose.capture_ns : src.pose.receive_ns;
  if (capture == 0 || capture == last_share_capture_) return;  // nothing new of the leader
  last_share_capture_ = capture;
  src.daemon_id = opt_.daemon_id.c_str();
  src.leader = names_[li].c_str();
  src.seq = ++share_seq_;
  src.record = record;
  src.fleet = fleet;
  const auto st = static_cast<core::FleetState>(fleet.state);
  if (st == core::FleetState::flying || st == core::FleetState::switching)
    for (const auto& tr : stack_.config().trajectories)
      if (tr.name == fleet.trajectory) {
        const core::Vec3 a = core::sample(tr, fleet.trajectory_time).acceleration;
        for (int k = 0; k < 3; ++k) src.acceleration[k] = a[k];
      }
  src.send_ns = mono;
  src.mono_to_real_ns = offset;
  if (!opt_.follower_daemons.empty()) src.sw = stack_.shared_switch().load();
  dds_->own_state = stack_.follower_state().load();  // its own followers (any late join's check)
  src.followers = &dds_->own_state;
  LeaderShareMsg m{};
  fill_share(m, src, dds_->paths, dds_->own);
  dds_write(dds_->share, &m);
  shares_.fetch_add(1, std::memory_order_relaxed);
}

void Bridge::take_references() {
  Dds& d = *dds_;
  constexpr std::size_t kMax = 8;
  void* samples[kMax] = {};
  dds_sample_info_t infos[kMax];
  const dds_return_t n = dds_take(d.reference, samples, infos, kMax, kMax);
  if (n <= 0) return;
  const std::int64_t rx = rt::mono_ns();
  for (dds_return_t k = 0; k < n; ++k) {  // in order: the last valid one is the latest
    if (!infos[k].valid_data) continue;
    std::string why;
    const auto r = reference_from(*static_cast<const PoseStamped*>(samples[k]), rx, why);
    if (!r) {
      if (rejected_.fetch_add(1) % 100 == 0)
        spdlog::warn("dds: leader reference refused: {} ({} so far)", why, rejected_.load());
      continue;
    }
    core::ReferenceSample s = *r;
    s.seq = ++ref_seq_;
    stack_.reference().store(s);
    references_.fetch_add(1, std::memory_order_relaxed);
  }
  dds_return_loan(d.reference, samples, n);
}

// The latest valid Path of those taken replaces the loop's (a refused one leaves it as it was).
void Bridge::take_paths() {
  Dds& d = *dds_;
  constexpr std::size_t kMax = 4;
  void* samples[kMax] = {};
  dds_sample_info_t infos[kMax];
  const dds_return_t n = dds_take(d.path, samples, infos, kMax, kMax);
  if (n <= 0) return;
  const std::int64_t rx = rt::mono_ns();
  const std::int64_t offset = realtime_ns() - rx;
  for (dds_return_t k = 0; k < n; ++k) {
    if (!infos[k].valid_data) continue;
    std::string why;
    if (!path_from(*static_cast<const PathMsg*>(samples[k]), rx, offset, d.path_scratch, why)) {
      if (paths_rejected_.fetch_add(1) % 100 == 0)
        spdlog::warn("dds: leader path refused: {} ({} so far)", why, paths_rejected_.load());
      continue;
    }
    d.path_scratch.seq = ++path_seq_;
    stack_.path().store(d.path_scratch);
    paths_.fetch_add(1, std::memory_order_relaxed);
  }
  dds_return_loan(d.path, samples, n);
}

void Bridge::publish() {
  Dds& d = *dds_;
  const daemon::FleetView fleet = stack_.status().fleet();
  if (fleet.tick == last_tick_) return;  // the loop has not ticked since: nothing new
  last_tick_ = fleet.tick;
  last_tick_ns_ = fleet.tick_ns;
  cycles_.fetch_add(1, std::memory_order_relaxed);
  const std::int64_t mono = rt::mono_ns();
  const std::int64_t real = realtime_ns();
  const std::int64_t offset = real - mono;
  std::size_t ntf = 0;
  for (std::size_t i = 0; i < names_.size(); ++i) {
    d.records[i] = stack_.status().drone(i);
    const mocap::BodySample s = stack_.poses().read(i);
    if (s.receive_ns > 0 && s.valid && s.capture_ns != last_capture_[i]) {
      last_capture_[i] = s.capture_ns;
      PoseStamped m{};
      fill_pose(m, s, offset);
      dds_write(d.pose[i], &m);
      fill_transform(d.transforms[ntf++], s, names_[i].c_str(), offset);
    }
    PoseStamped sp{};
    fill_setpoint(sp, d.records[i], real);
    dds_write(d.setpoint[i], &sp);
  }
  // The share here only when it did not go out after the tick's rc (no rc pass by this tick's
  // mid-gap); a bridge that runs late and finds a newer tick leaves that one to share_after_rc.
  if (d.share > 0 && leader_ >= 0 && fleet.tick_ns > shared_tick_ns_ &&
      (d.rc_sent.guard == 0 || mono - fleet.tick_ns >= loop_period_ns_ / 2)) {
    shared_tick_ns_ = fleet.tick_ns;
    if (d.rc_sent.guard > 0) shares_mid_gap_.fetch_add(1, std::memory_order_relaxed);
    publish_share(fleet, d.records[static_cast<std::size_t>(leader_)], rt::mono_ns(), offset);
  }
  if (d.follower > 0) publish_follower_state(mono, offset);
  if (ntf > 0) {
    TFMessage tf{};
    tf.transforms._maximum = static_cast<std::uint32_t>(ntf);
    tf.transforms._length = static_cast<std::uint32_t>(ntf);
    tf.transforms._buffer = d.transforms.data();
    tf.transforms._release = false;
    dds_write(d.tf, &tf);
  }
  if (mono - last_battery_ns_ >= kBatteryPeriodNs) {
    last_battery_ns_ = mono;
    for (std::size_t i = 0; i < names_.size(); ++i) {
      BatteryState b;
      fill_battery(b, d.records[i], real);
      dds_write(d.battery[i], &b);
    }
  }
  if (mono - last_status_ns_ >= kStatusPeriodNs) {
    last_status_ns_ = mono;
    FleetStatusMsg m{};
    fill_status(m, d.drones, fleet, d.records, names_, real, opt_.daemon_id.c_str());
    dds_write(d.status, &m);
  }
}

std::unique_ptr<daemon::Sidecar> make_bridge(daemon::FlightStack& stack) {
  if (!stack.config().dds.enabled) return nullptr;
  return std::make_unique<Bridge>(stack);
}

}  // namespace skein::dds
