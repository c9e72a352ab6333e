// Two daemons through the real ControlStep for formation switches across daemons
// (core/cross_switch.hpp): daemon A flies the leader uav1 and the follower uav2 and lists
// follower daemon lab-b; daemon B (lab-b) flies uav3 and uav4 as followers of A's leader. The
// share and B's follower state cross as the bridges would carry them (one tick late).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "fake_lab.hpp"

namespace skein::test::cross {

using skein::core::FleetState;
using skein::core::Slot;
using skein::core::Vec3;
using skein::daemon::OpKind;
using skein::daemon::OpReply;
using skein::daemon::OpRequest;

// The smallest distance between any two of three drones (positions or set-points).
inline double min_pair(const std::array<Vec3, 3>& p) {
  double m = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < 3; ++i)
    for (std::size_t j = i + 1; j < 3; ++j) m = std::min(m, (p[i] - p[j]).norm());
  return m;
}

// The one formation "tri" (uav2..uav4 behind the leader) and "wide", a column behind it.
inline const std::vector<Slot>& tri_slots() {
  static const std::vector<Slot> s = skein::core::make_triangle(3, 1.0).slots;
  return s;
}
inline const std::vector<Slot> kWide = {Slot{-1.0, 0, 0, 0}, Slot{-2.0, 0, 0, 0},
                                        Slot{-3.0, 0, 0, 0}};

inline skein::config::FormationSpec listed(const char* name, std::vector<std::string> drones,
                                           std::vector<Slot> slots) {
  skein::config::FormationSpec f;
  f.name = name;
  f.drones = std::move(drones);
  f.slots = std::move(slots);
  return f;
}

// A: uav1 (leader) and uav2; its formations name B's uav3 and uav4 too.
inline std::unique_ptr<skein::config::Config> leader_config() {
  auto c = skein::test::make_config(2);
  c->dds.enabled = true;
  c->dds.daemon_id = "lab-a";
  c->dds.follower_daemons = {"lab-b"};
  c->formations.clear();
  c->formations.push_back(listed("tri", {"uav2", "uav3", "uav4"}, tri_slots()));
  c->formations.push_back(listed("wide", {"uav2", "uav3", "uav4"}, kWide));
  return c;
}

// B: uav3 and uav4, its part of "tri" (split by hand, as in the two-daemon flight).
inline std::unique_ptr<skein::config::Config> follower_config() {
  auto c = skein::test::make_config(2);
  c->drones[0].name = "uav3";
  c->drones[1].name = "uav4";
  c->dds.enabled = true;
  c->dds.daemon_id = "lab-b";
  c->dds.remote_leader = "uav1";
  c->formations.clear();
  c->formations.push_back(listed("tri", {"uav3", "uav4"}, {tri_slots()[1], tri_slots()[2]}));
  return c;
}

struct Lab {
  FakeLab a{2, leader_config()};
  FakeLab b{2, follower_config()};
  skein::core::RemoteLeaderSample share;
  skein::core::FollowerSample state;  // B's, as A receives it
  bool sharing = true;                // A's share reaches B
  bool reporting = true;              // B's state reaches A
  bool acking = true;                 // B's ack reaches A
  bool marking = true;                // A's form-up mark (a shared form-up being planned) reaches B
  std::size_t claimed_total = 0;      // nonzero: A's share says it flies this many drones

  Lab() {
    b.remote_leader = &share;
    a.followers = std::span(&state, 1);
    // B's drones stand clear of A's on the ground (A's: (0, -1), (-1, 0)).
    b.drone(0).p = Vec3(-1.5, 1.5, 0);
    b.drone(1).p = Vec3(-2.5, -2.0, 0);
  }
  void tick(std::vector<OpRequest> ops = {}) {
    a.tick(std::move(ops));
    if (sharing) {
      share_leader(a, share);
      std::strcpy(share.formation, a.out().fleet.formation);
      std::strcpy(share.source, "lab-a");
      // Captured at a.t(), sent at once, received one tick later (its age counts).
      share.receive_ns = static_cast<std::int64_t>((a.t() + FakeLab::kDt) * 1e9);
      share.age_at_send_ns = static_cast<std::int64_t>(FakeLab::kDt * 1e9);
      share.sw = a.out().shared_switch;
      const auto& own = a.out().follower;  // A's own followers, as its bridge shares them
      share.n_followers = own.n;
      share.followers_total = claimed_total != 0 ? claimed_total : own.total;
      std::copy_n(own.drone, own.n, share.follower);
      if (!marking && share.sw.id == 0) share.sw.formup = false;
      // The bridge's offset from capture (0 before the go, as dds::fill_share sends it).
      share.sw.start_offset_s = share.sw.go ? share.sw.start_s - a.t() : 0.0;
      ++share.seq;
    }
    b.tick();
    if (reporting) {
      const std::uint32_t held = state.switch_ack;
      state = b.out().follower;
      if (!acking) state.switch_ack = held;
      state.receive_ns = static_cast<std::int64_t>((b.t() + FakeLab::kDt) * 1e9);
    }
  }
  void run(double s) {
    for (int k = 0; k < static_cast<int>(s / FakeLab::kDt + 0.5); ++k) tick();
  }
  // A's request, ticking both daemons until its reply (up to `limit` s).
  OpReply request(OpKind kind, const char* arg, double limit = 4.0) {
    OpRequest r;
    r.id = ++next_id;
    r.kind = kind;
    skein::daemon::set_field(r.arg, arg);
    a.replies.clear();
    tick({r});
    for (int k = 0; k < static_cast<int>(limit / FakeLab::kDt); ++k) {
      for (const auto& rep : a.replies)
        if (rep.id == r.id) return rep;
      tick();
    }
    return OpReply{};
  }
  // The three followers' world positions (actual) and set-points.
  std::array<Vec3, 3> positions() { return {a.drone(1).p, b.drone(0).p, b.drone(1).p}; }
  std::array<Vec3, 3> setpoints() {
    const auto sp = [](const skein::daemon::DroneView& v) {
      return Vec3(v.setpoint[0], v.setpoint[1], v.setpoint[2]);
    };
    return {sp(a.out().views[1]), sp(b.out().views[0]), sp(b.out().views[1])};
  }
  // Where slot s is in the world around A's leader now.
  Vec3 world(const Slot& s) {
    const auto& L = a.drone(0);
    return L.p + Vec3(std::cos(L.yaw) * s.lx - std::sin(L.yaw) * s.ly,
                      std::sin(L.yaw) * s.lx + std::cos(L.yaw) * s.ly, s.dz);
  }
  std::array<Slot, 3> slots() { return {a.step().slot(1), b.step().slot(0), b.step().slot(1)}; }
  void fly() {
    run(0.3);
    REQUIRE(a.request(OpKind::start, "tri", "hover").accepted);
    run(20.0);
    REQUIRE(a.step().supervisor().state() == FleetState::flying);
    REQUIRE(b.step().supervisor().state() == FleetState::flying);
  }
  std::uint64_t next_id = 1000;
};

}  // namespace skein::test::cross
