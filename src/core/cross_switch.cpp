// Formation switches across daemons: the pure rules (see cross_switch.hpp).
#include "skein/core/cross_switch.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace skein::core {

namespace {

bool finite_slot(const Slot& s) noexcept {
  return std::isfinite(s.lx) && std::isfinite(s.ly) && std::isfinite(s.dz) && std::isfinite(s.dyaw);
}

bool good_path(const SlotPath& p) noexcept {
  return finite_slot(p.start) && finite_slot(p.end) && std::isfinite(p.delay) && p.delay >= 0 &&
         std::isfinite(p.duration) && p.duration > 0 && std::isfinite(p.bump) &&
         std::isfinite(p.bump_ramp) && p.bump_ramp > 0 && p.bump_ramp <= 0.5;
}

bool same_name(const char* a, const std::string& b) noexcept {
  return std::strncmp(a, b.c_str(), kDroneNameLen) == 0 && b.size() < kDroneNameLen;
}

void copy_name(char (&dst)[kDroneNameLen], const char* src) noexcept {
  std::snprintf(dst, sizeof dst, "%s", src);
}

}  // namespace

double follower_sample_time(const FollowerSample& s) noexcept {
  return static_cast<double>(s.receive_ns - std::max<std::int64_t>(0, s.age_at_send_ns)) * 1e-9;
}

bool follower_fresh(const FollowerSample& s, double t, double timeout_s) noexcept {
  return s.receive_ns > 0 && t - follower_sample_time(s) <= timeout_s;
}

AckBook open_acks(std::uint32_t id, std::span<const FollowerSample> samples, double t) noexcept {
  AckBook b;
  b.id = id;
  b.since = t;
  b.n = std::min(samples.size(), kMaxFollowerDaemons);
  for (std::size_t k = 0; k < b.n; ++k)
    for (std::size_t i = 0; i < samples[k].n && i < kMaxDaemonDrones; ++i)
      b.needed[k] = b.needed[k] || samples[k].drone[i].active;
  return b;
}

AckVerdict take_acks(AckBook& book, std::span<const FollowerSample> samples, double t,
                     double timeout_s, std::size_t* missing) noexcept {
  if (book.id == 0) return AckVerdict::none;
  bool all = true;
  std::size_t first = book.n;
  for (std::size_t k = 0; k < book.n; ++k) {
    if (!book.needed[k]) continue;
    const bool now = k < samples.size() && samples[k].switch_ack == book.id &&
                     follower_fresh(samples[k], t, kFollowerTimeout_s);
    if (book.acked[k] && !now) {
      if (missing != nullptr) *missing = k;
      return AckVerdict::dropped;
    }
    book.acked[k] = now;
    if (!now) {
      all = false;
      if (first == book.n) first = k;
    }
  }
  if (all) return AckVerdict::all;
  if (t - book.since < timeout_s) return AckVerdict::waiting;
  if (missing != nullptr) *missing = first;
  return AckVerdict::timed_out;
}

void ack_refusal(char* out, std::size_t n, const char* daemon, std::uint32_t id, double timeout_s,
                 bool dropped, const char* what) noexcept {
  if (dropped) {
    std::snprintf(out, n, "follower daemon %.31s dropped %.10s %u after its ack: nobody moved",
                  daemon, what, static_cast<unsigned>(id));
    return;
  }
  std::snprintf(out, n,
                "follower daemon %.31s did not acknowledge %.10s %u within %.1f s: nobody moved",
                daemon, what, static_cast<unsigned>(id), timeout_s);
}

bool check_followers(std::span<const FollowerSample> samples, std::span<const std::string> ids,
                     double t, double timeout_s, char* why, std::size_t n,
                     bool forming_ok) noexcept {
  if (ids.size() > kMaxFollowerDaemons) {
    std::snprintf(why, n, "%zu follower daemons listed: at most %zu", ids.size(),
                  kMaxFollowerDaemons);
    return false;
  }
  for (std::size_t k = 0; k < ids.size(); ++k) {
    const FollowerSample none;
    const FollowerSample& s = k < samples.size() ? samples[k] : none;
    const char* id = ids[k].c_str();
    if (s.receive_ns <= 0) {
      std::snprintf(why, n, "follower daemon %.31s is silent (no state received)", id);
      return false;
    }
    if (!follower_fresh(s, t, timeout_s)) {
      std::snprintf(why, n, "follower daemon %.31s is silent (no state for %.1f s)", id,
                    t - follower_sample_time(s));
      return false;
    }
    if (std::strncmp(s.daemon_id, id, sizeof s.daemon_id) != 0) {
      std::snprintf(why, n, "follower daemon %.31s: its state comes from '%.31s'", id, s.daemon_id);
      return false;
    }
    if (s.n > kMaxDaemonDrones) {
      std::snprintf(why, n, "follower daemon %.31s reports %zu drones: at most %zu", id, s.n,
                    kMaxDaemonDrones);
      return false;
    }
    for (std::size_t i = 0; i < s.n; ++i) {
      const FollowerDrone& d = s.drone[i];
      if (d.name[0] == '\0' || d.name[kDroneNameLen - 1] != '\0') {
        std::snprintf(why, n, "follower daemon %.31s: drone %zu has no name", id, i + 1);
        return false;
      }
      if (!std::isfinite(d.lx) || !std::isfinite(d.ly) || !std::isfinite(d.dz) ||
          !finite_slot(d.slot)) {
        std::snprintf(why, n, "follower daemon %.31s: the state of %.31s is unknown (not finite)",
                      id, d.name);
        return false;
      }
    }
    if (!(s.formup_left_s >= 0 && s.formup_left_s <= kMaxFormupLeft_s)) {
      std::snprintf(why, n, "follower daemon %.31s: its form-up time left is not valid", id);
      return false;
    }
    if (s.formup_left_s > 0 && !forming_ok) {
      // Rounded up: "0.0 s left" would read as ready.
      std::snprintf(why, n, "follower daemon %.31s is still forming up (%.1f s left): nobody moved",
                    id, std::ceil(s.formup_left_s * 10.0) / 10.0);
      return false;
    }
    if (s.formup_held && !forming_ok) {
      std::snprintf(why, n,
                    "follower daemon %.31s holds its drones where they are (its form-up was not "
                    "flown): no switch: nobody moved",
                    id);
      return false;
    }
  }
  return true;
}

bool add_remote_followers(PlanRequest& q, std::span<const FollowerSample> samples, std::size_t base,
                          char* why, std::size_t n, bool formup) noexcept {
  std::size_t remote = 0;
  for (std::size_t k = 0; k < samples.size(); ++k)
    for (std::size_t i = 0; i < samples[k].n && i < kMaxDaemonDrones; ++i) {
      const FollowerDrone& d = samples[k].drone[i];
      if (!d.active) continue;
      if (++remote > kMaxSharedDrones || q.n >= kMaxDrones) {
        std::snprintf(why, n, "more than %zu remote followers in one switch", kMaxSharedDrones);
        return false;
      }
      q.drone[q.n] = remote_index(base, k, i);
      q.start[q.n] = formup ? Slot{d.lx, d.ly, d.slot.dz, d.slot.dyaw} : d.slot;
      q.current[q.n][0] = d.lx;
      q.current[q.n][1] = d.ly;
      q.current[q.n][2] = formup ? d.slot.dz : d.dz;
      if (formup) q.target[q.n] = d.slot;
      ++q.n;
    }
  return true;
}

bool formup_ready(std::span<const FollowerSample> samples, std::size_t n_ids, double t,
                  std::size_t* missing) noexcept {
  for (std::size_t k = 0; k < n_ids; ++k) {
    const bool ok = k < samples.size() && follower_fresh(samples[k], t, kFollowerTimeout_s) &&
                    (samples[k].n == 0 || samples[k].formup_wait);
    if (!ok) {
      if (missing != nullptr) *missing = k;
      return false;
    }
  }
  return true;
}

void add_fixed_followers(PlanRequest& q, std::span<const FollowerSample> samples,
                         double t) noexcept {
  q.n_fixed = 0;
  for (const FollowerSample& s : samples) {
    if (!follower_fresh(s, t, kFollowerTimeout_s)) continue;
    for (std::size_t i = 0; i < s.n && i < kMaxDaemonDrones; ++i) {
      const FollowerDrone& d = s.drone[i];
      if (!d.active || q.n_fixed + 2 > kMaxFixedPoints) continue;
      const double p[2][3] = {{d.lx, d.ly, d.dz}, {d.slot.lx, d.slot.ly, d.slot.dz}};
      for (const auto& x : p) {
        for (int c = 0; c < 3; ++c) q.fixed[q.n_fixed][c] = x[c];
        ++q.n_fixed;
      }
    }
  }
}

bool fixed_point_of(std::span<const FollowerSample> samples, double t, std::size_t k,
                    const char** drone, const char** daemon, bool* position) noexcept {
  std::size_t at = 0;
  for (const FollowerSample& s : samples) {
    if (!follower_fresh(s, t, kFollowerTimeout_s)) continue;
    for (std::size_t i = 0; i < s.n && i < kMaxDaemonDrones; ++i) {
      if (!s.drone[i].active || at + 2 > kMaxFixedPoints) continue;
      if (k == at || k == at + 1) {
        *drone = s.drone[i].name;
        *daemon = s.daemon_id;
        *position = k == at;
        return true;
      }
      at += 2;
    }
  }
  return false;
}

void share_plan(const PlanResult& p, std::span<const FollowerSample> samples, std::size_t base,
                std::uint32_t id, const char* formation, SharedSwitch& sw) noexcept {
  sw = SharedSwitch{};
  sw.id = id;
  std::snprintf(sw.formation, sizeof sw.formation, "%s", formation);
  sw.total_duration_s = p.total_duration_s;
  for (std::size_t k = 0; k < p.n && k < kMaxDrones; ++k) {
    if (p.drone[k] < static_cast<int>(base)) continue;
    const auto r = static_cast<std::size_t>(p.drone[k]) - base;
    const std::size_t daemon = r / kMaxDaemonDrones, drone = r % kMaxDaemonDrones;
    if (daemon >= samples.size() || drone >= samples[daemon].n || sw.n >= kMaxSharedDrones)
      continue;
    copy_name(sw.name[sw.n], samples[daemon].drone[drone].name);
    sw.path[sw.n] = p.path[k];
    ++sw.n;
  }
}

bool check_shared_switch(const SharedSwitch& sw, std::span<const std::string> names,
                         std::span<const bool> active, char* why, std::size_t n) noexcept {
  if (sw.id == 0) {
    std::snprintf(why, n, "switch id 0");
    return false;
  }
  if (sw.n > kMaxSharedDrones) {
    std::snprintf(why, n, "switch %u names %zu drones: at most %zu", static_cast<unsigned>(sw.id),
                  sw.n, kMaxSharedDrones);
    return false;
  }
  if (!std::isfinite(sw.total_duration_s) || sw.total_duration_s <= 0 ||
      !std::isfinite(sw.start_offset_s)) {
    std::snprintf(why, n, "switch %u: bad duration or start", static_cast<unsigned>(sw.id));
    return false;
  }
  if (sw.start_offset_s < kMinStartOffset_s || sw.start_offset_s > kMaxStartOffset_s) {
    std::snprintf(why, n, "switch %u: start offset %.2f s outside [%.1f, %.1f] s",
                  static_cast<unsigned>(sw.id), sw.start_offset_s, kMinStartOffset_s,
                  kMaxStartOffset_s);
    return false;
  }
  for (std::size_t k = 0; k < sw.n; ++k) {
    if (sw.name[k][0] == '\0' || sw.name[k][kDroneNameLen - 1] != '\0') {
      std::snprintf(why, n, "switch %u: path %zu has no drone name", static_cast<unsigned>(sw.id),
                    k + 1);
      return false;
    }
    if (!good_path(sw.path[k]) || sw.path[k].end_time() > sw.total_duration_s + 1e-9) {
      std::snprintf(why, n, "switch %u: the path of %.31s is not valid",
                    static_cast<unsigned>(sw.id), sw.name[k]);
      return false;
    }
    for (std::size_t j = 0; j < k; ++j)
      if (std::strncmp(sw.name[j], sw.name[k], kDroneNameLen) == 0) {
        std::snprintf(why, n, "switch %u names %.31s twice", static_cast<unsigned>(sw.id),
                      sw.name[k]);
        return false;
      }
  }
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i >= active.size() || !active[i]) continue;
    bool named = false;
    for (std::size_t k = 0; k < sw.n && !named; ++k) named = same_name(sw.name[k], names[i]);
    if (!named) {
      std::snprintf(why, n, "switch %u has no path for %.31s (active here)",
                    static_cast<unsigned>(sw.id), names[i].c_str());
      return false;
    }
  }
  return true;
}

void plan_from_shared(const SharedSwitch& sw, std::span<const std::string> names,
                      PlanResult& out) noexcept {
  out.op_id = sw.id;
  out.formation = -1;
  out.feasible = true;
  out.reason[0] = '\0';
  out.n = 0;
  out.total_duration_s = sw.total_duration_s;
  out.min_separation_m = 0;
  for (std::size_t k = 0; k < sw.n && k < kMaxSharedDrones; ++k)
    for (std::size_t i = 0; i < names.size(); ++i)
      if (same_name(sw.name[k], names[i]) && out.n < kMaxDrones) {
        out.drone[out.n] = static_cast<int>(i);
        out.path[out.n] = sw.path[k];
        ++out.n;
        break;
      }
}

}  // namespace skein::core
