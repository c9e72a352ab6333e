// The bridge's publish phase (see publish_phase.hpp).
#include "skein/dds/publish_phase.hpp"

namespace skein::dds {

std::int64_t next_publish_ns(std::int64_t tick_ns, bool published, std::int64_t now_ns,
                             std::int64_t period_ns, int divisor) noexcept {
  const std::int64_t p = period_ns > 0 ? period_ns : 1;
  const std::int64_t n = divisor > 0 ? divisor : 1;
  if (tick_ns <= 0) return now_ns + p / 2;
  const std::int64_t base = tick_ns + p / 2;
  const std::int64_t behind = now_ns - base;  // ceil(behind / p) for behind > 0, else <= 0
  const std::int64_t k_now = behind > 0 ? (behind + p - 1) / p : 0;
  const std::int64_t k_min = published ? n : 0;
  return base + (k_now > k_min ? k_now : k_min) * p;
}

ShareDue share_due(std::int64_t tick_ns, std::int64_t shared_ns, std::int64_t sent_ns) noexcept {
  if (tick_ns > shared_ns && sent_ns >= tick_ns && tick_ns > 0) return ShareDue::now;
  if (sent_ns > tick_ns && sent_ns > shared_ns) return ShareDue::poll;
  return ShareDue::wait;
}

std::int64_t next_wake_ns(std::int64_t next_publish, ShareDue due, std::int64_t now_ns) noexcept {
  if (due != ShareDue::poll) return next_publish;
  const std::int64_t poll = now_ns + kSharePollNs;
  return poll < next_publish ? poll : next_publish;
}

}  // namespace skein::dds
