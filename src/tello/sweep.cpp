// The discovery sweep (see sweep.hpp).
#include "skein/tello/sweep.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace skein::tello {
namespace {

// The rate limit lets a tick that came late catch up by at most this much sending time (a burst of
// rate_hz * 25 ms datagrams), never more.
constexpr std::int64_t kCatchUpNs = 25'000'000;

Command command_of(int step) noexcept {
  switch (step) {
    case 1:
      return Command::sn;
    case 2:
      return Command::battery;
    case 3:
      return Command::sdk;
    case 4:
      return Command::wifi;
    default:
      return Command::command;
  }
}

bool value_in(const Reply& r, double lo, double hi) noexcept {
  return r.kind == ReplyKind::value && r.has_number && r.number >= lo && r.number <= hi;
}

}  // namespace

Sweep::Sweep(const std::vector<std::uint32_t>& hosts, const SweepParams& params) : p_(params) {
  std::vector<std::uint32_t> sorted = hosts;
  std::sort(sorted.begin(), sorted.end());
  sorted.erase(std::unique(sorted.begin(), sorted.end()), sorted.end());
  hosts_.resize(sorted.size());
  for (std::size_t i = 0; i < sorted.size(); ++i) {
    hosts_[i].address = sorted[i];
    hosts_[i].drone.address = sorted[i];
  }
  for (const std::uint32_t a : hosts) {  // sweep order: as given, first occurrence
    const auto it = std::lower_bound(sorted.begin(), sorted.end(), a);
    const auto idx = static_cast<std::uint32_t>(it - sorted.begin());
    if (!hosts_[idx].ever_sent) {
      hosts_[idx].ever_sent = true;  // reused below as "already in order_"
      order_.push_back(idx);
    }
  }
  for (auto& h : hosts_) h.ever_sent = false;
  const double rate = std::isfinite(p_.rate_hz) && p_.rate_hz > 0 ? p_.rate_hz : 200.0;
  interval_ns_ = std::max<std::int64_t>(1, std::llround(1e9 / std::min(rate, 1e6)));
  done_ = hosts_.empty();
}

bool Sweep::covers(std::uint32_t address) const noexcept {
  return const_cast<Sweep*>(this)->find(address) != nullptr;
}

Sweep::Host* Sweep::find(std::uint32_t address) noexcept {
  const auto it = std::lower_bound(hosts_.begin(), hosts_.end(), address,
                                   [](const Host& h, std::uint32_t a) { return h.address < a; });
  return it != hosts_.end() && it->address == address ? &*it : nullptr;
}

void Sweep::advance(Host& h) noexcept {
  h.outstanding = false;
  h.step = h.step == Step::wifi ? Step::finished : static_cast<Step>(static_cast<int>(h.step) + 1);
}

void Sweep::tick(std::int64_t now, SweepTransport& tx) noexcept {
  if (done_) return;
  if (!started_set_) {
    started_set_ = true;
    started_ = now;
    next_send_ = now;
  }
  if (p_.total_timeout_ns > 0 && now - started_ >= p_.total_timeout_ns) {
    done_ = true;
    return;
  }
  bool all_finished = true;
  for (Host& h : hosts_) {
    if (h.outstanding && now - h.sent >= p_.reply_timeout_ns) {
      ++counters_.timeouts;
      h.outstanding = false;
      if (h.step == Step::command)
        h.step = Step::finished;  // no drone there
      else
        advance(h);  // this query is given up, the next one follows
    }
    if (h.step != Step::finished) all_finished = false;
  }
  if (all_finished) {
    done_ = true;
    return;
  }
  next_send_ = std::max(next_send_, now - kCatchUpNs);
  auto send = [&](Host& h) {
    tx.send_to(h.address, command_text(command_of(static_cast<int>(h.step))));
    ++counters_.sent;
    h.outstanding = true;
    h.ever_sent = true;
    h.sent = now;
    next_send_ += interval_ns_;
  };
  // Drones already found first (their queries finish the sweep), then new addresses in order.
  for (Host& h : hosts_) {
    if (next_send_ > now) return;
    if (h.answered && h.step != Step::finished && !h.outstanding && now - h.sent >= p_.min_gap_ns)
      send(h);
  }
  for (const std::uint32_t idx : order_) {
    if (next_send_ > now) return;
    Host& h = hosts_[idx];
    if (!h.ever_sent) send(h);
  }
}

void Sweep::answer(Host& h, const Reply& r, std::int64_t now) noexcept {
  if (h.step == Step::command) {
    if (r.kind == ReplyKind::value) {
      ++counters_.unexpected;
      return;
    }
    h.outstanding = false;
    if (r.kind == ReplyKind::ok) {
      h.answered = true;
      h.drone.reply_ms = static_cast<double>(now - h.sent) / 1e6;
      h.step = Step::sn;
    } else {
      h.step = Step::finished;  // it refused SDK mode: nothing to ask
    }
    return;
  }
  if (r.kind == ReplyKind::ok) {  // no query answers a bare ok
    ++counters_.unexpected;
    return;
  }
  switch (h.step) {
    case Step::sn:
      if (r.kind == ReplyKind::value && is_serial(r.text)) {
        std::memcpy(h.drone.serial, r.text.data(), r.text.size());
        h.drone.serial[r.text.size()] = '\0';
      }
      break;
    case Step::battery:
      if (value_in(r, 0, 100)) h.drone.battery = static_cast<int>(std::lround(r.number));
      break;
    case Step::sdk:
      if (value_in(r, 1, 999))
        h.drone.sdk = static_cast<int>(std::lround(r.number));
      else if (r.kind == ReplyKind::unknown_command)
        h.drone.sdk = 13;  // SDK 1.3 (a plain Tello) has no sdk?
      break;
    case Step::wifi:
      if (value_in(r, 0, 999)) h.drone.snr = static_cast<int>(std::lround(r.number));
      break;
    default:
      break;
  }
  advance(h);
}

bool Sweep::on_reply(std::uint32_t address, std::string_view bytes, std::int64_t now) noexcept {
  Host* h = find(address);
  if (h == nullptr) return false;
  ++counters_.replies;
  const Reply r = parse_reply(bytes);
  if (r.kind == ReplyKind::garbage) {
    ++counters_.garbage;  // the outstanding datagram still waits for its own reply
  } else if (!h->outstanding || done_) {
    ++counters_.unexpected;  // a second answer, or one after its timeout
  } else {
    answer(*h, r, now);
  }
  return true;
}

std::vector<SweptDrone> Sweep::found() const {
  std::vector<SweptDrone> out;
  for (const Host& h : hosts_)
    if (h.answered) out.push_back(h.drone);
  return out;
}

}  // namespace skein::tello
