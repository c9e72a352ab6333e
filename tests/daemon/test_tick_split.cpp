// ControlStep's tick in two parts (issue #18): control() makes the rc, the loop sends them, then
// record() writes the records, events and status views. The two together are step(), record
// for record; control() alone writes no drone's tick record.
#include <catch2/catch.hpp>

#include <cstring>
#include <string>

#include "fake_lab.hpp"

using namespace skein;
using core::FleetState;
using daemon::LogRecord;
using daemon::OpKind;

namespace {
int tick_records(const daemon::Outputs& o) {
  int n = 0;
  for (std::size_t k = 0; k < o.n_logs; ++k) n += o.logs[k].type == LogRecord::Type::tick;
  return n;
}

/// The tick's outputs of the two labs, field by field (records, events, views, rc, actions).
void check_same(const daemon::Outputs& a, const daemon::Outputs& b) {
  REQUIRE(a.n_logs == b.n_logs);
  REQUIRE(a.n_replies == b.n_replies);
  for (std::size_t k = 0; k < a.n_logs; ++k) {
    const LogRecord &x = a.logs[k], &y = b.logs[k];
    REQUIRE(x.type == y.type);
    CHECK(x.drone == y.drone);
    CHECK(x.tick == y.tick);
    CHECK(x.t_ns == y.t_ns);
    CHECK(x.fleet_state == y.fleet_state);
    if (x.type == LogRecord::Type::event) {
      CHECK(std::string(x.event.kind) == y.event.kind);
      CHECK(std::string(x.event.text) == y.event.text);
    } else if (x.type == LogRecord::Type::tick) {
      CHECK(x.record.mode == y.record.mode);
      CHECK(std::memcmp(x.record.position, y.record.position, sizeof x.record.position) == 0);
      CHECK(std::memcmp(x.record.setpoint, y.record.setpoint, sizeof x.record.setpoint) == 0);
      CHECK(x.record.formation_error == y.record.formation_error);
      CHECK(std::memcmp(x.record.rc, y.record.rc, sizeof x.record.rc) == 0);
      CHECK(x.record.battery == y.record.battery);
    }
  }
  for (std::size_t i = 0; i < a.views.size(); ++i) {
    CHECK(a.views[i].mode == b.views[i].mode);
    CHECK(a.views[i].battery == b.views[i].battery);
    CHECK(std::memcmp(a.views[i].position, b.views[i].position, sizeof a.views[i].position) == 0);
    CHECK(a.views[i].setpoint_ahead_s == b.views[i].setpoint_ahead_s);
    CHECK(a.rc[i].a == b.rc[i].a);
    CHECK(a.rc[i].b == b.rc[i].b);
    CHECK(a.rc[i].c == b.rc[i].c);
    CHECK(a.rc[i].d == b.rc[i].d);
    CHECK(a.rc[i].stream == b.rc[i].stream);
    CHECK(a.actions[i].seq == b.actions[i].seq);
  }
  CHECK(a.fleet.state == b.fleet.state);
  CHECK(std::string(a.fleet.formation) == b.fleet.formation);
}
}  // namespace

TEST_CASE("control step in two parts: control() then record() is step(), tick for tick") {
  for (const int n : {2, 5, 9}) {
    CAPTURE(n);
    test::FakeLab whole(n), split(n);
    split.split = true;
    int link_ticks = 0;
    auto both = [&](std::vector<daemon::OpRequest> ops) {
      whole.tick(ops);
      split.tick(ops);
      check_same(whole.out(), split.out());
      for (std::size_t k = 0; k < whole.out().n_logs; ++k)
        link_ticks += std::string(whole.out().logs[k].event.kind) == "link" &&
                      whole.out().logs[k].type == LogRecord::Type::event;
    };
    for (int k = 0; k < 10; ++k) both({});
    daemon::OpRequest start;
    start.id = 1;
    start.kind = OpKind::start;
    both({start});
    for (int k = 0; k < 400; ++k) both({});  // 8 s: take-off, form-up
    for (int k = 0; k < 1000 && split.step().supervisor().state() != FleetState::flying; ++k)
      both({});
    CHECK(split.step().supervisor().state() == FleetState::flying);
    CHECK(link_ticks >= 8 * n);  // the once-a-second link events were compared too
    daemon::OpRequest land;
    land.id = 2;
    land.kind = OpKind::land;
    both({land});
    for (int k = 0; k < 100; ++k) both({});
  }
}

TEST_CASE("control step in two parts: control() alone makes the rc and writes no tick record") {
  test::FakeLab lab(4);
  REQUIRE(lab.request(OpKind::start).accepted);
  lab.run(8.0);
  REQUIRE(lab.step().supervisor().state() == FleetState::flying);
  CHECK(tick_records(lab.out()) == 4);  // step(): one per drone
  CHECK(lab.out().fleet.trajectory_time == lab.step().supervisor().trajectory_time());
  lab.control_only = true;
  lab.tick();
  CHECK(tick_records(lab.out()) == 0);
  for (std::size_t i = 0; i < 4; ++i) CHECK(lab.out().rc[i].stream);
  // The fleet view is record()'s: last tick's still, the supervisor's clock moved on.
  CHECK(lab.out().fleet.trajectory_time < lab.step().supervisor().trajectory_time());
}
