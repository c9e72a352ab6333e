// Tests of core/formation_law: rc signs, saturation, feed-forward, zero error, sweep.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "skein/core/formation_law.hpp"
#include "skein/core/frames.hpp"

using namespace skein::core;

namespace {
LawGains p_only(double kp) {
  LawGains g;
  for (PidGains* p : {&g.xy, &g.z, &g.yaw}) {
    p->kp = kp;
    p->ki = 0.0;
    p->kd = 0.0;
    p->anti_windup = AntiWindup::none;
  }
  return g;
}
Pose pose(double x, double y, double z, double yaw) {
  return make_pose(Vec3(x, y, z), quat_from_yaw(yaw));
}
// The world point at body offset (fx, fy, fz) from a pose.
Vec3 ahead(const Pose& p, double fx, double fy, double fz) {
  const Vec2 w = body_to_world(Vec2(fx, fy), p.yaw);
  return p.position + Vec3(w.x(), w.y(), fz);
}
}  // namespace

TEST_CASE("to_rc rounds, saturates and rejects non-finite", "[formation_law]") {
  CHECK(to_rc(0.0) == 0);
  CHECK(to_rc(12.4) == 12);
  CHECK(to_rc(-12.6) == -13);
  CHECK(to_rc(100.4) == 100);
  CHECK(to_rc(1e300) == 100);
  CHECK(to_rc(-1e300) == -100);
  CHECK(to_rc(std::nan("")) == 0);
  CHECK(to_rc(INFINITY) == 0);
}

TEST_CASE("track_point: each body-frame error moves exactly one rc channel, with the right sign",
          "[formation_law]") {
  const LawGains g = p_only(40.0);
  for (double yaw : {0.0, 0.7, 2.0, -2.5, M_PI}) {
    const Pose self = pose(0.3, -0.8, 1.0, yaw);
    struct Case {
      double fx, fy, fz, dyaw;
      Rc expect_sign;
    };
    const Case cases[] = {
        {0.5, 0, 0, 0, {0, 1, 0, 0}},    // straight ahead -> forward (b > 0)
        {-0.5, 0, 0, 0, {0, -1, 0, 0}},  // behind -> back
        {0, 0.5, 0, 0, {-1, 0, 0, 0}},   // to the left -> a < 0 (a is right-positive)
        {0, -0.5, 0, 0, {1, 0, 0, 0}},   // to the right -> a > 0
        {0, 0, 0.5, 0, {0, 0, 1, 0}},    // above -> up
        {0, 0, -0.5, 0, {0, 0, -1, 0}},  // below -> down
        {0, 0, 0, 0.4, {0, 0, 0, -1}},   // target yaw CCW -> d < 0 (d is clockwise-positive)
        {0, 0, 0, -0.4, {0, 0, 0, 1}},
    };
    for (const Case& c : cases) {
      Target t;
      t.position = ahead(self, c.fx, c.fy, c.fz);
      t.yaw = yaw + c.dyaw;
      LawState st;
      const LawOutput out = track_point(t, self, g, st, 0.02);
      INFO("yaw " << yaw << " case " << c.fx << " " << c.fy << " " << c.fz << " " << c.dyaw);
      auto sign = [](int v) { return (v > 0) - (v < 0); };
      CHECK(sign(out.rc.a) == c.expect_sign.a);
      CHECK(sign(out.rc.b) == c.expect_sign.b);
      CHECK(sign(out.rc.c) == c.expect_sign.c);
      CHECK(sign(out.rc.d) == c.expect_sign.d);
      const int magnitude = c.dyaw != 0.0 ? 16 : 20;  // 40 * 0.4 rad or 40 * 0.5 m
      CHECK(std::abs(out.rc.a + out.rc.b + out.rc.c + out.rc.d) == magnitude);
    }
  }
}

TEST_CASE("follow: desired pose from the leader and the slot, signs in the follower frame",
          "[formation_law]") {
  const LawGains g = p_only(40.0);
  const Pose leader = pose(1.0, 2.0, 1.2, 0.9);
  Slot slot;
  slot.lx = -1.0;
  slot.ly = 0.6;
  slot.dz = 0.2;
  slot.dyaw = 0.3;
  const Vec2 off = body_to_world(Vec2(slot.lx, slot.ly), leader.yaw);
  const Vec3 want(1.0 + off.x(), 2.0 + off.y(), 1.4);
  const double want_yaw = 1.2;

  SECTION("zero error gives zero rc") {
    LawState st;
    const Pose f = pose(want.x(), want.y(), want.z(), want_yaw);
    const LawOutput out = follow(leader, nullptr, f, slot, g, st, 0.02);
    CHECK((out.desired_position - want).norm() < 1e-12);
    CHECK(out.desired_yaw == Approx(want_yaw));
    CHECK(out.body_error.norm() < 1e-12);
    CHECK(out.formation_error.norm() < 1e-12);
    CHECK(out.rc.a == 0);
    CHECK(out.rc.b == 0);
    CHECK(out.rc.c == 0);
    CHECK(out.rc.d == 0);
  }
  SECTION("follower yawed away, slot straight ahead of it: forward only") {
    const double fyaw = want_yaw;  // yaw matches, so only b moves
    // Put the follower 0.5 m behind the slot point along its own heading.
    const Vec3 p = want - Vec3(0.5 * std::cos(fyaw), 0.5 * std::sin(fyaw), 0.0);
    LawState st;
    const LawOutput out =
        follow(leader, nullptr, pose(p.x(), p.y(), p.z(), fyaw), slot, g, st, 0.02);
    CHECK(out.rc.b == 20);
    CHECK(out.rc.a == 0);
    CHECK(out.rc.c == 0);
    CHECK(out.rc.d == 0);
    CHECK(out.body_error.x() == Approx(0.5));
    // eq. 5: the error in the leader frame has the same length, rotated by e_psi.
    CHECK(out.formation_error.norm() == Approx(0.5));
    const Vec2 fe_world = body_to_world(out.formation_error, leader.yaw);
    CHECK(fe_world.x() == Approx(0.5 * std::cos(fyaw)));
    CHECK(fe_world.y() == Approx(0.5 * std::sin(fyaw)));
  }
  SECTION("slot to the follower's right: a > 0 only") {
    const Vec3 p = ahead(pose(want.x(), want.y(), want.z(), want_yaw), 0.0, 0.5, 0.0);
    LawState st;
    const LawOutput out =
        follow(leader, nullptr, pose(p.x(), p.y(), p.z(), want_yaw), slot, g, st, 0.02);
    CHECK(out.rc.a == 20);
    CHECK(out.rc.b == 0);
    CHECK(out.rc.c == 0);
    CHECK(out.rc.d == 0);
  }
}

TEST_CASE("rc saturates at +-100", "[formation_law]") {
  const LawGains g = p_only(40.0);
  const Pose self = pose(0, 0, 1.0, 0.4);
  Target t;
  t.position = ahead(self, 10.0, -10.0, 10.0);
  t.yaw = 0.4 + 3.0;
  LawState st;
  const LawOutput out = track_point(t, self, g, st, 0.02);
  CHECK(out.rc.b == 100);
  CHECK(out.rc.a == 100);
  CHECK(out.rc.c == 100);
  CHECK(out.rc.d == -100);
  t.position = ahead(self, -10.0, 10.0, -10.0);
  t.yaw = 0.4 - 3.0;
  LawState st2;
  const LawOutput out2 = track_point(t, self, g, st2, 0.02);
  CHECK(out2.rc.b == -100);
  CHECK(out2.rc.a == -100);
  CHECK(out2.rc.c == -100);
  CHECK(out2.rc.d == 100);
}

TEST_CASE("feed-forward adds the leader velocity rotated into the follower frame",
          "[formation_law]") {
  LawGains g = p_only(40.0);
  // The inverse model: 1/k = 50 rc per m/s on x, y, z; 60 rc per rad/s on yaw; no lag here
  // (tau = 0), so u_ff = v / k (the acceleration term has its own test).
  for (Axis a : {Axis::x, Axis::y, Axis::z}) g.model.axis(a) = AxisModel{0.02, 0.0, 0.0, 0.1};
  g.model.yaw = AxisModel{1.0 / 60.0, 0.0, 0.0, 0.1};
  const Pose leader = pose(0, 0, 1.0, 0.5);
  Slot slot;
  slot.lx = -1.0;
  const double fyaw = 1.3;
  const Vec2 off = body_to_world(Vec2(slot.lx, slot.ly), leader.yaw);
  const Pose f = pose(off.x(), off.y(), 1.0, fyaw);
  Slot s2 = slot;
  s2.dyaw = fyaw - leader.yaw;  // zero yaw error too
  LeaderMotion m;
  m.velocity = Vec3(0.3, -0.2, 0.1);
  LawState st;
  const LawOutput off_out = follow(leader, &m, f, s2, g, st, 0.02);  // feed-forward off
  CHECK(off_out.rc.a == 0);
  CHECK(off_out.rc.b == 0);
  CHECK(off_out.rc.c == 0);
  CHECK(off_out.rc.d == 0);

  g.leader_feedforward = true;
  LawState st2;
  const LawOutput on = follow(leader, &m, f, s2, g, st2, 0.02);
  const Vec3 vb = world_to_body(m.velocity, fyaw);
  CHECK(on.rc.b == to_rc(50.0 * vb.x()));
  CHECK(on.rc.a == to_rc(-50.0 * vb.y()));
  CHECK(on.rc.c == to_rc(50.0 * vb.z()));
  CHECK(on.rc.d == 0);
  CHECK(on.rc.b != 0);
  CHECK(on.rc.a != 0);

  // A turning leader: the slot point also moves with w x (R l^d), and d gets -ff * w.
  m.velocity = Vec3::Zero();
  m.yaw_rate = 0.5;
  LawState st3;
  const LawOutput turn = follow(leader, &m, f, s2, g, st3, 0.02);
  const Vec3 slot_v(-0.5 * off.y(), 0.5 * off.x(), 0.0);
  const Vec3 vb2 = world_to_body(slot_v, fyaw);
  CHECK(turn.rc.b == to_rc(50.0 * vb2.x()));
  CHECK(turn.rc.a == to_rc(-50.0 * vb2.y()));
  CHECK(turn.rc.d == to_rc(-60.0 * 0.5));

  // track_point's target velocity is fed forward the same way.
  Target t;
  t.position = f.position;
  t.yaw = fyaw;
  t.velocity = Vec3(0.0, 0.4, 0.0);
  LawState st4;
  const LawOutput tp = track_point(t, f, g, st4, 0.02);
  const Vec3 vb3 = world_to_body(t.velocity, fyaw);
  CHECK(tp.rc.b == to_rc(50.0 * vb3.x()));
  CHECK(tp.rc.a == to_rc(-50.0 * vb3.y()));
}

TEST_CASE("feed-forward through the inverse model: (v + tau a) / k per body axis, per sign",
          "[formation_law]") {
  LawGains g = p_only(0.0);  // no feedback: rc is the feed-forward alone
  g.leader_feedforward = true;
  g.model.x = AxisModel{0.015, 0.0, 0.4, 0.1};
  g.model.y = AxisModel{0.010, 0.020, 0.3, 0.1};  // asymmetric: k_neg for leftward... negative u
  g.model.z = AxisModel{0.012, 0.0, 0.5, 0.1};
  const double yaw = 0.7;
  const Pose self = pose(1.0, 2.0, 1.0, yaw);
  for (double sx : {-1.0, 1.0})
    for (double sy : {-1.0, 1.0}) {
      Target t;
      t.position = self.position;
      t.yaw = yaw;
      // Body-frame velocity and acceleration, put in the world frame.
      const Vec3 vb(0.3 * sx, 0.2 * sy, 0.1), ab(0.5 * sx, -0.4 * sy, 0.2);
      t.velocity = body_to_world(vb, yaw);
      t.acceleration = body_to_world(ab, yaw);
      LawState st;
      const LawOutput out = track_point(t, self, g, st, 0.02);
      INFO("sx " << sx << " sy " << sy);
      CHECK(out.rc.b == to_rc((vb.x() + 0.4 * ab.x()) / 0.015));
      const double uy_v = vb.y() + 0.3 * ab.y();
      CHECK(out.rc.a == to_rc(-uy_v / (uy_v < 0 ? 0.020 : 0.010)));  // a = -u_y (rc a: right)
      CHECK(out.rc.c == to_rc((vb.z() + 0.5 * ab.z()) / 0.012));
      // Signs per axis: forward motion -> b > 0, leftward (body +y) -> a < 0, up -> c > 0.
      CHECK((out.rc.b > 0) == (vb.x() + 0.4 * ab.x() > 0));
      CHECK((out.rc.a < 0) == (uy_v > 0));
      CHECK(out.rc.c > 0);
    }
  // A turning leader's slot point accelerates towards the turn centre: -w^2 R l^d.
  const Pose leader = pose(0, 0, 1.0, 0.0);
  Slot slot;
  slot.lx = -1.0;  // behind: the slot point is at (-1, 0); w^2 r points to +x (forward)
  LeaderMotion m;
  m.yaw_rate = 0.5;
  const Pose f = pose(-1.0, 0.0, 1.0, 0.0);
  LawGains gy = g;
  gy.model.y = AxisModel{0.015, 0.0, 0.0, 0.1};
  gy.model.yaw = AxisModel{0.0155, 0.0, 0.0, 0.1};
  LawState st;
  const LawOutput turn = follow(leader, &m, f, slot, gy, st, 0.02);
  // v = w x r = (0, -0.5, 0) (body y negative: rightward), a = -w^2 r = (0.25, 0, 0).
  CHECK(turn.rc.b == to_rc(0.4 * 0.25 / 0.015));
  CHECK(turn.rc.a == to_rc(0.5 / 0.015));
  CHECK(turn.rc.d == to_rc(-0.5 / 0.0155));
}

TEST_CASE("feed-forward of a moving slot: R(psi_L) dl^d/dt joins the slot point's velocity",
          "[formation_law]") {
  LawGains g = p_only(0.0);
  g.leader_feedforward = true;
  for (Axis a : {Axis::x, Axis::y, Axis::z}) g.model.axis(a) = AxisModel{0.02, 0.0, 0.0, 0.1};
  const double lyaw = M_PI / 2;  // leader faces +y: its forward is the world's +y
  const Pose leader = pose(0, 0, 1.0, lyaw);
  Slot slot;
  slot.lx = -1.0;
  const Vec2 off = body_to_world(Vec2(slot.lx, slot.ly), lyaw);
  const Pose f = pose(off.x(), off.y(), 1.0, 0.0);  // follower faces +x, on its slot
  Slot s2 = slot;
  s2.dyaw = -lyaw;
  LeaderMotion m;
  m.slot_velocity = Vec3(0.2, 0.0, 0.1);  // the slot moves forward (leader frame) and up
  LawState st;
  const LawOutput out = follow(leader, &m, f, s2, g, st, 0.02);
  // Leader-forward is world +y, i.e. the follower's body left (+y): rc a = -u_y.
  CHECK(out.rc.a == to_rc(-0.2 / 0.02));
  CHECK(out.rc.b == 0);
  CHECK(out.rc.c == to_rc(0.1 / 0.02));
}

TEST_CASE("a sweep of forward error gives a monotone, saturating forward command",
          "[formation_law]") {
  const LawGains g = p_only(40.0);
  const Pose self = pose(0.5, 0.5, 1.0, -1.1);
  int prev = -101;
  for (int i = -40; i <= 40; ++i) {
    const double e = i * 0.1;
    Target t;
    t.position = ahead(self, e, 0.0, 0.0);
    t.yaw = self.yaw;
    LawState st;
    const LawOutput out = track_point(t, self, g, st, 0.02);
    CHECK(out.rc.b >= prev);
    CHECK(out.rc.b == to_rc(40.0 * e));
    CHECK(out.rc.a == 0);
    CHECK((e > 0) == (out.rc.b > 0));
    prev = out.rc.b;
  }
  CHECK(prev == 100);
}

TEST_CASE("non-finite input or dt gives rc 0 and leaves the PID state alone", "[formation_law]") {
  const LawGains g = p_only(40.0);
  const Pose leader = pose(0, 0, 1, 0);
  Pose bad = pose(1, 1, 1, 0);
  bad.position.x() = std::nan("");
  LawState st;
  st.x.integral = 0.25;
  const LawOutput out = follow(leader, nullptr, bad, Slot{}, g, st, 0.02);
  CHECK(out.rc.a == 0);
  CHECK(out.rc.b == 0);
  CHECK(out.rc.c == 0);
  CHECK(out.rc.d == 0);
  CHECK(st.x.integral == 0.25);
  const LawOutput out2 = follow(leader, nullptr, pose(2, 0, 1, 0), Slot{}, g, st, 0.0);
  CHECK(out2.rc.b == 0);
  const LawOutput out3 = follow(leader, nullptr, pose(2, 0, 1, 0), Slot{}, g, st, std::nan(""));
  CHECK(out3.rc.b == 0);
}
