// ControlStep's tick in two parts (issue #18): control() makes the rc, the loop sends them, then
// record() writes the records, events and status views. control() alone makes the final rc,
// actions and replies (record() changes none of them); control() alone writes no tick record.
// control() in parts (control_fleet(), control_drones() chunk by chunk: loop.rc_chunk) makes
// what control() makes.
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

/// The command outputs (rc, actions, replies) are the same in a and b.
void check_same_commands(const daemon::Outputs& a, const daemon::Outputs& b) {
  REQUIRE(a.rc.size() == b.rc.size());
  for (std::size_t i = 0; i < a.rc.size(); ++i) {
    CAPTURE(i);
    CHECK(a.rc[i].a == b.rc[i].a);
    CHECK(a.rc[i].b == b.rc[i].b);
    CHECK(a.rc[i].c == b.rc[i].c);
    CHECK(a.rc[i].d == b.rc[i].d);
    CHECK(a.rc[i].stream == b.rc[i].stream);
    CHECK(a.actions[i].action == b.actions[i].action);
    CHECK(a.actions[i].seq == b.actions[i].seq);
  }
  REQUIRE(a.n_replies == b.n_replies);
  for (std::size_t k = 0; k < a.n_replies; ++k) {
    CHECK(a.replies[k].id == b.replies[k].id);
    CHECK(a.replies[k].accepted == b.replies[k].accepted);
    CHECK(std::string(a.replies[k].reason) == b.replies[k].reason);
  }
}
}  // namespace

TEST_CASE("control step in two parts: control() makes the final rc, actions and replies") {
  // The loop sends control()'s rc before record() runs: record() must not change any of them.
  for (const int n : {2, 5, 9}) {
    CAPTURE(n);
    test::FakeLab lab(n);
    lab.split = true;
    int replies = 0, actions = 0, moving = 0;
    auto tick = [&](std::vector<daemon::OpRequest> ops) {
      lab.tick(ops);
      check_same_commands(lab.after_control, lab.out());
      replies += static_cast<int>(lab.after_control.n_replies);
      for (int i = 0; i < n; ++i) {
        const auto& rc = lab.after_control.rc[static_cast<std::size_t>(i)];
        actions +=
            lab.after_control.actions[static_cast<std::size_t>(i)].action != core::Action::none;
        moving += rc.stream && (rc.a != 0 || rc.b != 0 || rc.c != 0 || rc.d != 0);
      }
    };
    for (int k = 0; k < 10; ++k) tick({});
    daemon::OpRequest start;
    start.id = 1;
    start.kind = OpKind::start;
    tick({start});
    for (int k = 0; k < 400; ++k) tick({});  // 8 s: take-off, form-up
    for (int k = 0; k < 1000 && lab.step().supervisor().state() != FleetState::flying; ++k)
      tick({});
    CHECK(lab.step().supervisor().state() == FleetState::flying);
    daemon::OpRequest land;
    land.id = 2;
    land.kind = OpKind::land;
    tick({land});
    for (int k = 0; k < 100; ++k) tick({});
    // Not vacuous: control() alone answered both requests, sent actions and moving rc.
    CHECK(replies == 2);
    CHECK(actions >= 2 * n);  // take-off and land, each drone
    CHECK(moving > 0);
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

TEST_CASE(
    "control step in chunks: control_fleet() then control_drones() make what control() does") {
  // The pipelined loop (loop.rc_chunk) hands each chunk's rc over as soon as it is computed: the
  // parts, in order, must make the same rc, actions, replies and records as one control().
  for (const int n : {1, 5, 9}) {
    for (const std::size_t chunk :
         {std::size_t{1}, std::size_t{2}, std::size_t{4}, std::size_t{32}})
      for (const std::size_t growth : {std::size_t{1}, std::size_t{2}}) {
        CAPTURE(n, chunk, growth);
        test::FakeLab whole(n), parts(n);
        whole.split = true;
        parts.chunk = chunk;
        parts.chunk_growth = growth;
        int moving = 0, replies = 0;
        auto tick = [&](std::vector<daemon::OpRequest> ops) {
          whole.tick(ops);
          parts.tick(ops);
          check_same_commands(whole.after_control, parts.after_control);
          check_same_commands(whole.out(), parts.out());
          CHECK(tick_records(whole.out()) == tick_records(parts.out()));
          replies += static_cast<int>(parts.after_control.n_replies);
          for (int i = 0; i < n; ++i) {
            const auto& rc = parts.after_control.rc[static_cast<std::size_t>(i)];
            moving += rc.stream && (rc.a != 0 || rc.b != 0 || rc.c != 0 || rc.d != 0);
          }
        };
        for (int k = 0; k < 5; ++k) tick({});
        daemon::OpRequest start;
        start.id = 1;
        start.kind = OpKind::start;
        tick({start});
        for (int k = 0; k < 450; ++k) tick({});  // 9 s: take-off, form-up, flying
        daemon::OpRequest land;
        land.id = 2;
        land.kind = OpKind::land;
        tick({land});
        for (int k = 0; k < 50; ++k) tick({});
        // Not vacuous: both requests answered, the drones flown with moving rc.
        CHECK(replies == 2);
        CHECK(moving > 0);
      }
  }
}
