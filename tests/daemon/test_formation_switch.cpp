// daemon::FormationSwitch: the form-up / switch phases, every transition and refusal, with a
// scripted planner (no threads) and an idle supervisor (no active followers needed here).
#include <catch2/catch.hpp>

#include <memory>
#include <string>
#include <vector>

#include "skein/daemon/formation_switch.hpp"

using namespace skein;
using core::FleetState;
using daemon::FormationSwitch;
using Phase = daemon::FormationSwitch::Phase;
using Polled = daemon::FormationSwitch::Polled;

namespace {

struct ScriptedPlanner final : daemon::Planner {
  bool accept = true;
  bool has = false;
  int submitted = 0;
  std::unique_ptr<daemon::PlanResult> next = std::make_unique<daemon::PlanResult>();
  bool submit(const daemon::PlanRequest&) noexcept override {
    if (!accept) return false;
    ++submitted;
    return true;
  }
  bool poll(daemon::PlanResult& out) noexcept override {
    if (!has) return false;
    out = *next;
    has = false;
    return true;
  }
  // The next poll returns a result for op with one path (drone 1 to `end` over `duration`).
  void result(std::uint64_t op, bool feasible, core::Slot end = {}, double duration = 2.0,
              int formation = 1) {
    *next = daemon::PlanResult{};
    next->op_id = op;
    next->formation = formation;
    next->feasible = feasible;
    if (!feasible) std::snprintf(next->reason, sizeof next->reason, "no safe transition: x");
    next->n = 1;
    next->drone[0] = 1;
    next->path[0].start = core::Slot{-1.0, 1.0, 0, 0};
    next->path[0].end = end;
    next->path[0].duration = duration;
    next->total_duration_s = duration;
    has = true;
  }
};

struct Fixture {
  core::Supervisor sup{core::SupervisorParams{}, {"uav1", "uav2", "uav3"}, 0};
  ScriptedPlanner planner;
  FormationSwitch fs{3};
  std::vector<core::Slot> cur{core::Slot{}, core::Slot{-1, 1, 0, 0}, core::Slot{-1, -1, 0, 0}};
  std::vector<core::Slot> target{core::Slot{-1, 0, 0, 0}, core::Slot{-2, 0, 0, 0}};
  int formation = 0;
  daemon::PlanLimits lim;
  void formup() { fs.request_formup(sup, 0, cur, formation, lim, planner); }
  bool request(std::uint64_t op) {
    return fs.request_switch(op, 1, target, sup, 0, cur, formation, lim, planner);
  }
};

}  // namespace

TEST_CASE("formation switch: idle refuses nothing, blocks nothing, flies the commanded slot") {
  Fixture f;
  CHECK(f.fs.phase() == Phase::idle);
  CHECK(f.fs.switch_refusal() == nullptr);
  CHECK_FALSE(f.fs.blocks_reload());
  CHECK(f.fs.slot(1, 0.0, f.cur[1]).lx == -1.0);
  CHECK(f.fs.poll(f.planner, FleetState::flying, 0.0) == Polled::nothing);
}

TEST_CASE("formation switch: form-up planning -> flying -> idle when its paths are done") {
  Fixture f;
  f.formup();
  CHECK(f.planner.submitted == 1);
  REQUIRE(f.fs.phase() == Phase::formup_planning);
  CHECK(std::string(f.fs.switch_refusal()) == "the followers are still forming up");
  CHECK(f.fs.blocks_reload());
  f.planner.result(0, true, core::Slot{-1, 1, 0, 0}, 2.0);
  CHECK(f.fs.poll(f.planner, FleetState::forming, 10.0) == Polled::formup_started);
  REQUIRE(f.fs.phase() == Phase::formup_flying);
  CHECK(std::string(f.fs.switch_refusal()) == "the followers are still forming up");
  CHECK_FALSE(f.fs.blocks_reload());  // a reload may land while the followers fly to the slots
  // on the path: halfway between its start and end
  CHECK(f.fs.slot(1, 11.0, f.cur[1]).ly == Approx(1.0));
  CHECK(f.fs.slot(1, 11.0, f.cur[1]).lx == Approx(-1.0));
  CHECK(f.fs.slot(2, 11.0, f.cur[2]).ly == -1.0);  // no path: its commanded slot
  f.fs.advance(FleetState::forming, 11.9, f.cur, f.formation);
  CHECK(f.fs.phase() == Phase::formup_flying);
  f.fs.advance(FleetState::flying, 12.0, f.cur, f.formation);
  CHECK(f.fs.phase() == Phase::idle);
  CHECK(f.formation == 0);
}

TEST_CASE("formation switch: form-up ends when the fleet leaves forming/flying") {
  Fixture f;
  f.formup();
  f.planner.result(0, true);
  REQUIRE(f.fs.poll(f.planner, FleetState::flying, 0.0) == Polled::formup_started);
  f.fs.advance(FleetState::holding, 0.1, f.cur, f.formation);
  CHECK(f.fs.phase() == Phase::idle);
}

TEST_CASE("formation switch: a form-up plan is dropped, refused or lost") {
  SECTION("the fleet left forming before the plan came: dropped, the late plan is stale") {
    Fixture f;
    f.formup();
    CHECK(f.fs.poll(f.planner, FleetState::holding, 0.0) == Polled::nothing);
    CHECK(f.fs.phase() == Phase::idle);
    f.planner.result(0, false);
    CHECK(f.fs.poll(f.planner, FleetState::forming, 0.1) == Polled::nothing);  // no event
    CHECK(f.fs.phase() == Phase::idle);
  }
  SECTION("infeasible: straight to the slots") {
    Fixture f;
    f.formup();
    f.planner.result(0, false);
    CHECK(f.fs.poll(f.planner, FleetState::forming, 0.0) == Polled::formup_unplanned);
    CHECK(std::string(f.fs.result().reason) == "no safe transition: x");
    CHECK(f.fs.phase() == Phase::idle);
  }
  SECTION("back when the fleet is no longer forming or flying (in the same tick): not flown") {
    Fixture f;
    f.formup();
    f.planner.result(0, true);
    // taking_off is neither: the pending form-up is dropped first, the plan then is stale
    CHECK(f.fs.poll(f.planner, FleetState::taking_off, 0.0) == Polled::nothing);
    CHECK(f.fs.phase() == Phase::idle);
  }
  SECTION("a busy planner loses the form-up: idle, straight to the slots") {
    Fixture f;
    f.planner.accept = false;
    f.formup();
    CHECK(f.fs.phase() == Phase::idle);
  }
  SECTION("while a switch is being planned no form-up is submitted") {
    Fixture f;
    REQUIRE(f.request(5));
    f.formup();
    CHECK(f.planner.submitted == 1);
    CHECK(f.fs.phase() == Phase::switch_planning);
  }
  SECTION("while forming up the followers hold where they took off (leader frame)") {
    Fixture f;
    f.formup();
    // the idle supervisor has no active followers: the start slots stay the defaults
    CHECK(f.fs.slot(1, 0.0, f.cur[1]).lx == 0.0);
    CHECK(f.fs.slot(1, 0.0, f.cur[1]).ly == 0.0);
  }
}

TEST_CASE("formation switch: switch planning -> ready -> flying -> idle with the new slots") {
  Fixture f;
  REQUIRE(f.request(7));
  REQUIRE(f.fs.phase() == Phase::switch_planning);
  CHECK(std::string(f.fs.switch_refusal()) == "a formation switch is being planned");
  CHECK(f.fs.blocks_reload());
  // a stale result (another op) is dropped, the phase waits on
  f.planner.result(6, true);
  CHECK(f.fs.poll(f.planner, FleetState::flying, 0.0) == Polled::nothing);
  CHECK(f.fs.phase() == Phase::switch_planning);
  f.planner.result(7, true, core::Slot{-2.0, 0, 0, 0}, 3.0, 1);
  REQUIRE(f.fs.poll(f.planner, FleetState::flying, 1.0) == Polled::switch_ready);
  CHECK(f.fs.phase() == Phase::switch_planning);
  CHECK(f.fs.result().op_id == 7);
  f.fs.begin_switch(1.0);
  REQUIRE(f.fs.phase() == Phase::switch_flying);
  CHECK(f.fs.plan().op_id == 7);
  CHECK(f.fs.switch_refusal() == nullptr);  // a switch may follow a switch
  CHECK(f.fs.switch_flying());
  CHECK(f.fs.blocks_reload());
  CHECK(f.fs.slot(1, 4.0, f.cur[1]).lx == Approx(-2.0));  // path's end
  f.fs.advance(FleetState::switching, 4.5, f.cur, f.formation);
  CHECK(f.fs.phase() == Phase::switch_flying);
  CHECK(f.cur[1].lx == -1.0);
  f.fs.advance(FleetState::flying, 4.6, f.cur, f.formation);
  CHECK(f.fs.phase() == Phase::idle);
  CHECK(f.cur[1].lx == -2.0);  // the follower keeps its path's end
  CHECK(f.cur[1].ly == 0.0);
  CHECK(f.cur[2].lx == -1.0);  // not in the plan: unchanged
  CHECK(f.formation == 1);
}

TEST_CASE("formation switch: refused, infeasible, busy, reset") {
  SECTION("infeasible plan: idle, the caller refuses") {
    Fixture f;
    REQUIRE(f.request(7));
    f.planner.result(7, false);
    CHECK(f.fs.poll(f.planner, FleetState::flying, 0.0) == Polled::switch_infeasible);
    CHECK(f.fs.phase() == Phase::idle);
    CHECK(f.fs.result().op_id == 7);
  }
  SECTION("the supervisor refuses the ready plan: abandoned, idle, slots unchanged") {
    Fixture f;
    REQUIRE(f.request(7));
    f.planner.result(7, true, core::Slot{-2.0, 0, 0, 0});
    REQUIRE(f.fs.poll(f.planner, FleetState::flying, 0.0) == Polled::switch_ready);
    f.fs.abandon_switch();
    CHECK(f.fs.phase() == Phase::idle);
    f.fs.advance(FleetState::flying, 1.0, f.cur, f.formation);
    CHECK(f.cur[1].lx == -1.0);
    CHECK(f.formation == 0);
  }
  SECTION("a busy planner: false, nothing changed") {
    Fixture f;
    f.planner.accept = false;
    CHECK_FALSE(f.request(7));
    CHECK(f.fs.phase() == Phase::idle);
  }
  SECTION("reset (a new start) drops any phase") {
    Fixture f;
    REQUIRE(f.request(7));
    f.fs.reset();
    CHECK(f.fs.phase() == Phase::idle);
    f.planner.result(7, true);
    CHECK(f.fs.poll(f.planner, FleetState::flying, 0.0) == Polled::nothing);  // stale now
  }
  SECTION("a request in the tick the previous switch ended finishes that switch first") {
    Fixture f;
    REQUIRE(f.request(7));
    f.planner.result(7, true, core::Slot{-2.0, 0, 0, 0}, 3.0, 1);
    REQUIRE(f.fs.poll(f.planner, FleetState::flying, 0.0) == Polled::switch_ready);
    f.fs.begin_switch(0.0);
    REQUIRE(f.request(8));
    CHECK(f.fs.phase() == Phase::switch_planning);
    CHECK(f.cur[1].lx == -2.0);
    CHECK(f.formation == 1);
  }
}

TEST_CASE("formation switch: a refused request says why (busy planner or too many remote)") {
  Fixture f;
  char why[160] = {};
  f.planner.accept = false;
  CHECK_FALSE(f.fs.request_switch(1, 1, f.target, f.sup, 0, f.cur, f.formation, f.lim, f.planner,
                                  {}, why, sizeof why));
  CHECK(std::string(why) == "the switch planner is busy");
  f.planner.accept = true;
  std::vector<core::FollowerSample> remote(3);
  for (auto& s : remote) {
    s.n = core::kMaxDaemonDrones;
    for (std::size_t i = 0; i < s.n; ++i) s.drone[i].active = true;
  }
  why[0] = '\0';
  CHECK_FALSE(f.fs.request_switch(2, 1, f.target, f.sup, 0, f.cur, f.formation, f.lim, f.planner,
                                  remote, why, sizeof why));
  CHECK(std::string(why) == "more than 32 remote followers in one switch");
  CHECK(f.planner.submitted == 0);
  CHECK(f.fs.phase() == Phase::idle);
  // Without a buffer: still refused, nothing written.
  CHECK_FALSE(
      f.fs.request_switch(3, 1, f.target, f.sup, 0, f.cur, f.formation, f.lim, f.planner, remote));
}

// Across daemons (core/cross_switch.hpp): the form-up is held (the followers stay where they
// took off) until the caller begins it; a held plan's result is kept, not flown at once.
TEST_CASE("formation switch: a held form-up holds, keeps its plan and flies it from its start") {
  Fixture f;
  const core::Slot commanded{-3, 3, 0, 0};
  f.fs.hold_formup(f.sup, 0, f.cur);
  REQUIRE(f.fs.phase() == Phase::formup_held);
  CHECK(f.fs.blocks_reload());
  CHECK(std::string(f.fs.switch_refusal()) == "the followers are still forming up");
  CHECK(f.fs.slot(1, 0.0, commanded).lx != -3.0);  // where it took off, not the commanded slot
  f.planner.result(0, true, core::Slot{-2, 2, 0, 0});
  CHECK(f.fs.poll(f.planner, FleetState::forming, 0.0) == Polled::nothing);  // not asked
  CHECK(f.planner.has);
  f.planner.has = false;
  const core::FollowerSample none[1] = {};
  SECTION("a held request: its result is ready, not flown, until begin_formup") {
    REQUIRE(f.fs.request_formup(f.sup, 0, f.cur, 0, f.lim, f.planner, none, 0.0, true));
    CHECK(f.fs.phase() == Phase::formup_planning);
    f.planner.result(0, true, core::Slot{-2, 2, 0, 0});
    CHECK(f.fs.poll(f.planner, FleetState::forming, 1.0) == Polled::formup_ready);
    CHECK(f.fs.phase() == Phase::formup_held);
    CHECK(f.fs.result().path[0].end.lx == -2.0);
    f.fs.begin_formup(2.0);  // a start ahead: on the path's start until then
    CHECK(f.fs.phase() == Phase::formup_flying);
    CHECK(f.fs.slot(1, 1.5, commanded).lx == -1.0);
    CHECK(f.fs.slot(1, 4.0, commanded).lx == Approx(-2.0));
    int formation = 0;
    f.fs.advance(FleetState::forming, 4.1, f.cur, formation);
    CHECK(f.fs.phase() == Phase::idle);
  }
  SECTION("a held request unplanned, or back after the fleet left forming: still holding") {
    REQUIRE(f.fs.request_formup(f.sup, 0, f.cur, 0, f.lim, f.planner, none, 0.0, false));
    f.planner.result(0, false);
    CHECK(f.fs.poll(f.planner, FleetState::forming, 1.0) == Polled::formup_unplanned);
    CHECK(f.fs.phase() == Phase::formup_held);
    REQUIRE(f.fs.request_formup(f.sup, 0, f.cur, 0, f.lim, f.planner, none, 0.0, false));
    CHECK(f.fs.poll(f.planner, FleetState::holding, 1.0) == Polled::nothing);
    CHECK(f.fs.phase() == Phase::formup_held);
  }
  SECTION("the fleet down ends the hold; holding (leader lost) does not") {
    int formation = 0;
    f.fs.advance(FleetState::holding, 1.0, f.cur, formation);
    CHECK(f.fs.phase() == Phase::formup_held);
    f.fs.advance(FleetState::landing, 1.0, f.cur, formation);
    CHECK(f.fs.phase() == Phase::idle);
  }
}
