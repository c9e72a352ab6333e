// The aligned loop's wait, as a function of times (plan_aligned, frame_starts_tick), and the one
// case of wait_aligned that the old window got wrong (issue #18).
#include <catch2/catch.hpp>

#include <cstdint>
#include <cstdlib>
#include <vector>

#include "skein/rt/clock.hpp"
#include "skein/rt/frame_signal.hpp"
#include "skein/rt/tick_waiter.hpp"

using skein::rt::AlignedPlan;
using skein::rt::frame_starts_tick;
using skein::rt::plan_aligned;

namespace {

/// A deterministic jitter in [-amp, amp] for frame j (a small LCG; no clock, no libc rand).
std::int64_t jitter(std::int64_t j, std::int64_t amp) {
  if (amp == 0) return 0;
  const std::uint64_t x =
      static_cast<std::uint64_t>(j) * 6364136223846793005ULL + 1442695040888963407ULL;
  return static_cast<std::int64_t>((x >> 33) % static_cast<std::uint64_t>(2 * amp + 1)) - amp;
}

/// The latest of `f` at or before `t`, 0 if none.
std::int64_t latest_at(const std::vector<std::int64_t>& f, std::int64_t t) {
  std::int64_t m = 0;
  for (std::int64_t x : f)
    if (x <= t) m = x;
  return m;
}

/// The first of `f` at or after `t` and after `used`, -1 if none.
std::int64_t first_from(const std::vector<std::int64_t>& f, std::int64_t t, std::int64_t used) {
  for (std::int64_t x : f)
    if (x >= t && x > used) return x;
  return -1;
}

struct Sweep {
  long ticks = 0, missed = 0, outside_spin = 0, off_deadline = 0, missed_old_window = 0;
};

/// A free-running loop deadline grid (period) against a mocap grid (frame = 2 x half) of phase
/// `phase` whose receive times jitter by up to `amp`: each tick plans its window when the previous
/// tick is done (from the latest frame then), refines the spin from the latest frame before the
/// window opens (as wait_aligned does), and takes the first frame in its window it has not seen.
Sweep sweep(std::int64_t period, std::int64_t half, std::int64_t spin, std::int64_t phase,
            std::int64_t amp) {
  const std::int64_t frame = 2 * half;
  const std::int64_t t0 = 1'000'000'000;  // the loop's start
  std::vector<std::int64_t> f;
  for (std::int64_t j = 0; j < 2000; ++j)
    f.push_back(t0 - 10 * frame + phase + j * frame + jitter(j, amp));
  Sweep s;
  std::int64_t done = t0, used = latest_at(f, t0);
  for (std::int64_t k = 1; k <= 100; ++k) {
    const std::int64_t deadline = t0 + k * period;
    const AlignedPlan p = plan_aligned(deadline, half, spin, latest_at(f, done), used);
    const AlignedPlan q = plan_aligned(p.expect_ns, half, spin, latest_at(f, p.open_ns), used);
    const std::int64_t rx = first_from(f, p.open_ns, used);
    ++s.ticks;
    // The old window, [deadline - half, deadline + half]: is the frame nearest the deadline in it?
    const std::int64_t near_deadline = first_from(f, deadline - half, 0);
    if (near_deadline < 0 || near_deadline >= deadline + half) ++s.missed_old_window;
    std::int64_t wake = p.close_ns;
    if (rx < 0 || rx >= p.close_ns) {
      ++s.missed;
    } else {
      wake = rx;
      if (rx < q.spin_from_ns || rx > q.spin_until_ns) ++s.outside_spin;
      if (std::llabs(rx - deadline) > half + 2 * amp) ++s.off_deadline;
    }
    used = latest_at(f, wake);
    done = wake + 300'000;  // the tick's compute
  }
  return s;
}

}  // namespace

TEST_CASE("plan_aligned: the window is centred on the frame expected nearest the deadline") {
  // 100 ns frames (half 50): frames at 1000 + k x 100.
  AlignedPlan p = plan_aligned(1230, 50, 0, 1000);
  CHECK(p.expect_ns == 1200);
  CHECK(p.open_ns == 1150);
  CHECK(p.close_ns == 1250);
  CHECK(p.spin_from_ns == p.close_ns);  // no spin
  CHECK(p.spin_until_ns == p.close_ns);
  CHECK(plan_aligned(1260, 50, 0, 1000).expect_ns == 1300);
  CHECK(plan_aligned(1250, 50, 0, 1000).expect_ns == 1300);  // a tie goes to the later frame
  CHECK(plan_aligned(1249, 50, 0, 1000).expect_ns == 1200);
  CHECK(plan_aligned(1000, 50, 0, 1000).expect_ns == 1000);  // the latest frame itself
  CHECK(plan_aligned(940, 50, 0, 1000).expect_ns == 900);    // a stamp after the deadline
  CHECK(plan_aligned(700, 50, 0, 1000).expect_ns == 700);    // floor, not truncation, below 0
  // Never a window that holds the frame the previous tick saw: the next one instead.
  CHECK(plan_aligned(1230, 50, 0, 1200, 1200).expect_ns == 1300);
  CHECK(plan_aligned(1230, 50, 0, 1200, 1160).expect_ns == 1300);  // 1160 in [1150, 1250]
  CHECK(plan_aligned(1230, 50, 0, 1200, 1100).expect_ns == 1200);  // a frame no tick has seen
  CHECK(plan_aligned(1330, 50, 0, 1200, 1200).expect_ns == 1300);  // nearest already later
  // No frame yet: the window around the deadline.
  p = plan_aligned(5000, 50, 20, 0);
  CHECK(p.expect_ns == 5000);
  CHECK(p.open_ns == 4950);
  CHECK(p.close_ns == 5050);
  CHECK(p.spin_from_ns == 4980);
  CHECK(p.spin_until_ns == 5020);
  // A spin wider than the window is clipped to it.
  p = plan_aligned(1230, 50, 80, 1000);
  CHECK(p.spin_from_ns == 1150);
  CHECK(p.spin_until_ns == 1250);
}

TEST_CASE("plan_aligned: sweep of deadlines and stamps keeps the rule's invariants") {
  for (std::int64_t half : {50, 51, 4'166'666}) {
    for (std::int64_t rx : {1, 999, 1000, 123'456'789}) {
      for (std::int64_t d = rx - 7 * half; d < rx + 9 * half; d += half / 7 + 1) {
        const AlignedPlan p = plan_aligned(d, half, half / 3, rx);
        CHECK((p.expect_ns - rx) % (2 * half) == 0);  // on the frame grid
        CHECK(p.expect_ns - d <= half);               // the nearest frame to the deadline
        CHECK(d - p.expect_ns < half);
        for (std::int64_t used = rx - 5 * half; used <= rx; used += half / 3 + 1) {
          if (used <= 0) continue;
          const AlignedPlan u = plan_aligned(d, half, half / 3, rx, used);
          CHECK((u.expect_ns - rx) % (2 * half) == 0);
          CHECK(u.open_ns > used);  // the seen frame is not in the window
          CHECK(u.expect_ns >= p.expect_ns);
          // Later than the nearest only as far as it must be: one frame earlier holds `used`.
          if (u.expect_ns > p.expect_ns) CHECK(u.open_ns - 2 * half <= used);
        }
        CHECK(p.close_ns - p.open_ns == 2 * half);
        CHECK(p.open_ns <= p.spin_from_ns);
        CHECK(p.spin_from_ns <= p.expect_ns);
        CHECK(p.expect_ns <= p.spin_until_ns);
        CHECK(p.spin_until_ns <= p.close_ns);
      }
    }
  }
}

TEST_CASE("notify_lag_ns: the receiver's decode time, clamped to a quarter frame") {
  using skein::rt::notify_lag_ns;
  CHECK(notify_lag_ns(1080, 1000, 400) == 80);
  CHECK(notify_lag_ns(1000, 1000, 400) == 0);
  CHECK(notify_lag_ns(990, 1000, 400) == 0);     // a notify stamp before the receive stamp
  CHECK(notify_lag_ns(1500, 1000, 400) == 200);  // at most half / 2
  CHECK(notify_lag_ns(0, 1000, 400) == 0);       // no notify yet
  CHECK(notify_lag_ns(1080, 0, 400) == 0);       // no frame yet
}

TEST_CASE("frame_starts_tick: a frame inside the window that no tick has seen, only") {
  CHECK(frame_starts_tick(1200, 1150, 1000));
  CHECK(frame_starts_tick(1150, 1150, 1000));        // at the opening
  CHECK_FALSE(frame_starts_tick(1149, 1150, 1000));  // before it: the previous tick's
  CHECK_FALSE(frame_starts_tick(1200, 1150, 1200));  // the one the previous tick saw
  CHECK_FALSE(frame_starts_tick(0, -100, -200));     // no frame yet
}

TEST_CASE("aligned ticks against a free-running mocap grid: every tick gets its frame") {
  // Issue #18: the window used to be centred on the tick's deadline. The 50 Hz deadline grid runs
  // free against the 120 Hz frame grid, so in some runs one of the five frame phases sits at a
  // window edge and a frame's jitter flips that tick to the window's end (a pose a frame old;
  // the frame's rc a loop period later). The window centred on the expected frame takes every
  // frame whose jitter is under half the window, at every phase.
  struct Rates {
    double loop_hz, mocap_hz;
  };
  for (const Rates r : {Rates{50, 120}, Rates{50, 100}, Rates{100, 120}, Rates{120, 120},
                        Rates{30, 240}, Rates{100, 360}}) {
    const auto period = static_cast<std::int64_t>(1e9 / r.loop_hz);
    const auto half = static_cast<std::int64_t>(0.5e9 / r.mocap_hz);
    for (const std::int64_t amp : std::vector<std::int64_t>{0, 20'000, 300'000, half / 2 - 1}) {
      long old_misses = 0;
      for (std::int64_t phase = 0; phase < 2 * half; phase += 2 * half / 61 + 1) {
        const Sweep s = sweep(period, half, 50'000, phase, amp);
        INFO("loop " << r.loop_hz << " Hz, mocap " << r.mocap_hz << " Hz, jitter +-" << amp
                     << " ns, phase " << phase << " ns");
        CHECK(s.missed == 0);
        CHECK(s.off_deadline == 0);  // within half a frame (+ jitter) of the deadline
        if (2 * amp < 50'000) CHECK(s.outside_spin == 0);  // the spin catches the frame
        old_misses += s.missed_old_window;
      }
      // The scenario is one the deadline-centred window fails (jitter of a few hundred us).
      INFO("loop " << r.loop_hz << " Hz, mocap " << r.mocap_hz << " Hz, jitter +-" << amp);
      if (amp >= 300'000 && period - 2 * half > 1000) CHECK(old_misses > 0);
    }
  }
}

TEST_CASE(
    "aligned wait: a frame that came inside the window before the wait began starts the tick") {
  // The old wait read the frame sequence after its sleep to the window's opening, so a frame that
  // arrived between the opening and the loop's wake-up (a late wake from that sleep) counted as
  // the previous tick's, and the tick waited to the window's end. Here the frame is already in
  // the window (half 500 ms around it) before wait_aligned is called.
  using skein::rt::FrameSignal;
  using skein::rt::mono_ns;
  using skein::rt::TickWake;
  using skein::rt::wait_aligned;
  FrameSignal s;
  const std::int64_t half = 500'000'000;
  const std::int64_t rx = mono_ns();
  s.notify(rx);
  const std::int64_t deadline = rx + 100'000'000;  // the frame nearest it: rx itself
  const AlignedPlan p = plan_aligned(deadline, half, 0, rx);
  REQUIRE(p.expect_ns == rx);
  bool by_frame = false;
  const TickWake w = wait_aligned(deadline, half, s, by_frame, 0, 0);
  CHECK(by_frame);
  CHECK(w.wake_ns < p.close_ns);  // it did not wait for the window's end (rx + 500 ms)
  CHECK(w.late_ns == w.wake_ns - rx);
  // The same frame, already seen by the previous tick: this tick waits for a new one, to the end.
  const std::int64_t h2 = 3'000'000;
  const std::int64_t d2 = mono_ns();
  const AlignedPlan p2 = plan_aligned(d2, h2, 0, rx);
  const TickWake w2 = wait_aligned(d2, h2, s, by_frame, 0, rx);
  CHECK_FALSE(by_frame);
  CHECK(w2.wake_ns >= p2.close_ns);
}
