// daemon::resolve / check_reload: operator requests -> commands, and their texts.
#include <catch2/catch.hpp>

#include <cstring>
#include <string>

#include "fake_lab.hpp"
#include "skein/daemon/operator_commands.hpp"

using namespace skein;
using daemon::OpKind;

namespace {
daemon::OpRequest op(OpKind k, const char* arg = "", const char* arg2 = "") {
  daemon::OpRequest r;
  r.kind = k;
  daemon::set_field(r.arg, arg);
  daemon::set_field(r.arg2, arg2);
  return r;
}
}  // namespace

TEST_CASE("operator commands: names resolve to indices with the acceptance texts") {
  auto cfg = test::make_config(3);
  daemon::resolve_generated_formations(*cfg);
  cfg->default_formation = "tri";
  cfg->default_trajectory = "hover";
  auto q = daemon::resolve(op(OpKind::start, "column", "circle"), *cfg);
  REQUIRE(q.ok);
  CHECK(q.cmd.kind == core::CommandKind::start);
  CHECK(q.formation == 1);
  CHECK(q.trajectory == 1);
  CHECK(std::string(q.text) == "starting: formation column, trajectory circle");
  q = daemon::resolve(op(OpKind::start), *cfg);
  REQUIRE(q.ok);
  CHECK(std::string(q.text) == "starting: formation tri, trajectory hover");
  q = daemon::resolve(op(OpKind::land, "uav3"), *cfg);
  REQUIRE(q.ok);
  CHECK(q.cmd.drone == 2);
  CHECK(std::string(q.text) == "landing uav3");
  q = daemon::resolve(op(OpKind::land), *cfg);
  CHECK(q.cmd.drone == -1);
  CHECK(std::string(q.text) == "landing all");
  CHECK(std::string(daemon::resolve(op(OpKind::stop), *cfg).text) == "landing all, then idle");
  CHECK(std::string(daemon::resolve(op(OpKind::hold), *cfg).text) == "holding");
  CHECK(std::string(daemon::resolve(op(OpKind::emergency), *cfg).text) == "EMERGENCY: motors off");
  q = daemon::resolve(op(OpKind::trajectory, "circle"), *cfg);
  CHECK(q.trajectory == 1);
  CHECK(std::string(q.text) == "trajectory circle (forming up at its start first)");
  q = daemon::resolve(op(OpKind::formation, "line"), *cfg);
  CHECK(q.ok);
  CHECK(q.cmd.kind == core::CommandKind::formation);
  CHECK(q.formation == 2);
}

TEST_CASE("operator commands: unknown names and kinds are refused with the texts") {
  auto cfg = test::make_config(3);
  daemon::resolve_generated_formations(*cfg);
  const auto refused = [&](const daemon::OpRequest& r) {
    const auto q = daemon::resolve(r, *cfg);
    CHECK_FALSE(q.ok);
    return std::string(q.text);
  };
  CHECK(refused(op(OpKind::start, "nope")) == "unknown formation 'nope'");
  CHECK(refused(op(OpKind::start, "tri", "nope")) == "unknown trajectory 'nope'");
  CHECK(refused(op(OpKind::land, "uav9")) == "unknown drone 'uav9'");
  CHECK(refused(op(OpKind::trajectory)) == "unknown trajectory ''");
  CHECK(refused(op(OpKind::formation, "nope")) == "unknown formation 'nope'");
  CHECK(refused(op(OpKind::reload)) == "unknown request");
}

TEST_CASE("operator commands: reload checks, in their order") {
  auto cur = test::make_config(3);
  daemon::resolve_generated_formations(*cur);
  char why[160] = {};
  auto next = std::make_unique<config::Config>(*cur);
  auto c =
      daemon::check_reload(*cur, *next, false, core::FleetState::flying, 0, 0, why, sizeof why);
  CHECK(c.refusal == nullptr);
  CHECK(c.running);
  CHECK(c.formation == 0);
  CHECK(c.trajectory == 0);
  c = daemon::check_reload(*cur, *next, true, core::FleetState::flying, 0, 0, why, sizeof why);
  CHECK(std::string(c.refusal) == "reload refused during a formation switch or form-up");
  next->formations[0].name = "renamed";
  c = daemon::check_reload(*cur, *next, false, core::FleetState::flying, 0, 0, why, sizeof why);
  CHECK(std::string(c.refusal) == "reload would remove the formation or trajectory in use");
  c = daemon::check_reload(*cur, *next, false, core::FleetState::idle, 0, 0, why, sizeof why);
  CHECK(c.refusal == nullptr);  // not running: falls back to the defaults
  CHECK(c.formation == -1);
  next->formations[0].drones[0] = "ghost";
  c = daemon::check_reload(*cur, *next, false, core::FleetState::idle, 0, 0, why, sizeof why);
  CHECK(std::string(c.refusal) == "formation 'renamed' names unknown drone 'ghost'");
  next->drones[1].ip = "10.0.0.1";
  c = daemon::check_reload(*cur, *next, false, core::FleetState::idle, 0, 0, why, sizeof why);
  CHECK(std::string(c.refusal) == "reload cannot change the drones or the leader");
}

TEST_CASE("operator commands: reload refuses a dds section differing in a startup field") {
  auto cur = test::make_config(3);
  daemon::resolve_generated_formations(*cur);
  cur->dds.present = true;
  cur->dds.enabled = true;
  cur->dds.follower_daemons = {"b"};
  cur->dds.peers = {"127.0.0.2"};
  char why[160] = {};
  const auto refusal = [&](auto change) {
    auto next = std::make_unique<config::Config>(*cur);
    change(next->dds);
    const auto c =
        daemon::check_reload(*cur, *next, false, core::FleetState::flying, 0, 0, why, sizeof why);
    return std::string(c.refusal ? c.refusal : "");
  };
  CHECK(refusal([](dds::DdsOptions&) {}).empty());
  CHECK(refusal([](dds::DdsOptions& d) { d.reference_timeout_s = 1.0; }).empty());
  const auto msg = [](const char* f) {
    return std::string("reload: dds.") + f + " differs: restart skeind to change it";
  };
  CHECK(refusal([](dds::DdsOptions& d) { d.enabled = false; }) == msg("enabled"));
  CHECK(refusal([](dds::DdsOptions& d) { d.domain = 3; }) == msg("domain"));
  CHECK(refusal([](dds::DdsOptions& d) { d.ns = "/other"; }) == msg("namespace"));
  CHECK(refusal([](dds::DdsOptions& d) { d.daemon_id = "x"; }) == msg("daemon_id"));
  CHECK(refusal([](dds::DdsOptions& d) { d.remote_leader = "a"; }) == msg("remote_leader"));
  CHECK(refusal([](dds::DdsOptions& d) { d.follower_daemons.push_back("c"); }) ==
        msg("follower_daemons"));
  CHECK(refusal([](dds::DdsOptions& d) { d.follower_daemons[0] = "c"; }) ==
        msg("follower_daemons"));
  CHECK(refusal([](dds::DdsOptions& d) { d.follower_daemons.clear(); }) == msg("follower_daemons"));
  CHECK(refusal([](dds::DdsOptions& d) { d.peers.clear(); }) == msg("peers"));
  CHECK(refusal([](dds::DdsOptions& d) { d.interface = "lo"; }) == msg("interface"));
  CHECK(refusal([](dds::DdsOptions& d) { d.publish_divisor = 2; }) == msg("publish_divisor"));
}
