// Every fault of a real lab, injected in flight into the real skein-sim through its fault
// endpoint (include/skein/sim/faults.hpp's grammar, one line per UDP datagram to sim.control,
// 127.0.0.1:9900 in config/sim.yaml), with the real skeind flying the formation. Each behaviour
// is judged from the sim's ground truth and `skeinctl --json status` (mode, reason, retired,
// link, flight per drone) and gets its own named boolean. Bounded waits only; the bounds are
// generous (these flights also run under ASan and TSan on a loaded machine) and nothing asserts
// how fast anything happens.
//
// Already tested elsewhere (not repeated here): SIGTERM mid-flight (test_flight.cpp), an invalid
// reload mid-flight (test_operate.cpp), a control-socket peer without permission (daemon tests).
#include <catch2/catch.hpp>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "lab.hpp"

using namespace std::chrono_literals;
using skein::itest::fault;
using skein::itest::GtRow;
using skein::itest::Lab;
using skein::itest::Process;
using skein::itest::read_gt;
using skein::itest::wait_until;

namespace {

nlohmann::json drone_of(const nlohmann::json& status, const std::string& name) {
  if (status.contains("drones"))
    for (const auto& d : status["drones"])
      if (d.value("name", "") == name) return d;
  return nlohmann::json::object();
}

std::string field(const nlohmann::json& status, const std::string& name, const char* key) {
  const auto d = drone_of(status, name);
  return d.contains(key) && d[key].is_string() ? d[key].get<std::string>() : "";
}

bool retired(const nlohmann::json& status, const std::string& name) {
  const auto d = drone_of(status, name);
  return d.contains("retired") && d["retired"].is_boolean() && d["retired"].get<bool>();
}

/// Status snapshots taken while waiting: what the daemon said, in order.
struct Watch {
  std::vector<nlohmann::json> seen;
  /// Polls status until `pred` holds on a snapshot or `timeout` passes; every snapshot is kept.
  bool until(Lab& lab, const std::function<bool(const nlohmann::json&)>& pred,
             std::chrono::milliseconds timeout) {
    return wait_until(
        [&] {
          seen.push_back(lab.status());
          return pred(seen.back());
        },
        timeout, 100ms);
  }
  void for_(Lab& lab, std::chrono::milliseconds d) {
    until(
        lab, [](const nlohmann::json&) { return false; }, d);
  }
  bool ever(const std::function<bool(const nlohmann::json&)>& pred) const {
    return std::any_of(seen.begin(), seen.end(), pred);
  }
  /// Every change of the fleet state or a drone's mode/reason/link/flight, one line each.
  std::string trace() const {
    std::string out, prev;
    for (const auto& s : seen) {
      std::string line = s.value("state", "?");
      if (s.contains("drones"))
        for (const auto& d : s["drones"])
          line += " | " + d.value("name", "?") + " " + d.value("mode", "?") + "/" +
                  d.value("reason", "?") + " link " + d.value("link", "?") + " " +
                  d.value("flight", "?") + (d.value("retired", false) ? " retired" : "");
      if (line != prev) out += line + "\n";
      prev = line;
    }
    return out;
  }
  /// The index of the first snapshot satisfying pred (or seen.size()).
  std::size_t first(const std::function<bool(const nlohmann::json&)>& pred) const {
    return static_cast<std::size_t>(std::find_if(seen.begin(), seen.end(), pred) - seen.begin());
  }
};

/// The sim time of the newest ground-truth row (the CSV is flushed every 0.25 s).
double gt_now(Lab& lab) {
  const auto rows = read_gt(lab.gt());
  const auto it = rows.find(lab.cfg.leader);
  return it == rows.end() || it->second.empty() ? 0.0 : it->second.back().t;
}

/// The worst distance, over ground-truth rows with t in [t0, t1], of each follower in `who` from
/// its slot of `formation` in the leader's frame (the slot named for it in the config).
double slot_error_over(Lab& lab, const std::string& formation, const std::vector<std::string>& who,
                       double t0, double t1) {
  const auto rows = read_gt(lab.gt());
  const skein::config::FormationSpec* spec = nullptr;
  for (const auto& f : lab.cfg.formations)
    if (f.name == formation) spec = &f;
  REQUIRE(spec != nullptr);
  const auto& L = rows.at(lab.cfg.leader);
  double worst = 0;
  for (const auto& name : who) {
    const skein::core::Slot* slot = nullptr;
    for (std::size_t j = 0; j < spec->drones.size() && j < spec->slots.size(); ++j)
      if (spec->drones[j] == name) slot = &spec->slots[j];
    REQUIRE(slot != nullptr);
    const auto& F = rows.at(name);
    for (std::size_t k = 0; k < std::min(L.size(), F.size()); ++k) {
      if (F[k].t < t0 || F[k].t > t1) continue;
      const double dx = F[k].x - L[k].x, dy = F[k].y - L[k].y;
      const double lx = std::cos(L[k].yaw) * dx + std::sin(L[k].yaw) * dy;
      const double ly = -std::sin(L[k].yaw) * dx + std::cos(L[k].yaw) * dy;
      worst = std::max(worst, std::hypot(lx - slot->lx, ly - slot->ly));
    }
  }
  return worst;
}

/// Ground-truth motion of one drone over [t0, t1]: how far it strayed horizontally from where it
/// was at t0, its lowest altitude, and its fastest descent (m/s over 0.1 s).
struct Motion {
  double max_drift = 0, min_z = 1e9, max_sink = 0;
  int rows = 0;
};
Motion motion_over(Lab& lab, const std::string& name, double t0, double t1) {
  const auto rows = read_gt(lab.gt());
  const auto& R = rows.at(name);
  Motion m;
  const GtRow* start = nullptr;
  for (std::size_t k = 0; k < R.size(); ++k) {
    if (R[k].t < t0 || R[k].t > t1) continue;
    if (!start) start = &R[k];
    ++m.rows;
    m.max_drift = std::max(m.max_drift, std::hypot(R[k].x - start->x, R[k].y - start->y));
    m.min_z = std::min(m.min_z, R[k].z);
    if (k >= 20) m.max_sink = std::max(m.max_sink, (R[k - 20].z - R[k].z) / (R[k].t - R[k - 20].t));
  }
  return m;
}

bool landed_in_gt(Lab& lab, const std::string& name) {
  const auto rows = read_gt(lab.gt());
  const auto it = rows.find(name);
  return it != rows.end() && !it->second.empty() && it->second.back().motor == "landed" &&
         it->second.back().z < 0.05;
}

/// Takes off and waits until the default formation is flying and formed (slot error < 0.25 m).
void fly_formed(Lab& lab) {
  REQUIRE(lab.ctl("start") == 0);
  REQUIRE(lab.wait_state("flying", 90s));
  double err = 1e9;
  const bool formed = wait_until(
      [&] { return (err = lab.slot_error(lab.cfg.default_formation)) < 0.25; }, 30s, 500ms);
  INFO("slot error after form-up: " << err);
  REQUIRE(formed);
}

const std::vector<std::string> kFollowers{"uav2", "uav3"};

}  // namespace

TEST_CASE("faults: 20 % loss of commands, replies and state on every drone - flies and lands") {
  Lab lab("natnet");
  for (const auto& d : lab.cfg.drones)
    for (const char* dir : {"commands", "replies", "state"})
      REQUIRE(fault("loss " + d.name + " " + dir + " 0.2") == "ok");
  fly_formed(lab);  // takeoff and form-up under loss too
  // The leader flies the circle (0.5 m/s), so lost rc commands and state show as tracking error.
  REQUIRE(lab.ctl("trajectory circle") == 0);
  REQUIRE(lab.wait_state("flying", 30s));
  std::this_thread::sleep_for(3s);  // the speed ramp-in
  const double t0 = gt_now(lab);
  std::this_thread::sleep_for(10s);
  const double t1 = gt_now(lab);
  const double err = slot_error_over(lab, lab.cfg.default_formation, kFollowers, t0, t1);
  INFO("worst follower slot error over " << (t1 - t0) << " s of the circle under 20 % loss: " << err
                                         << " m");
  // Bound: 0.45 m (the clean hover holds 0.25 m after form-up, test_flight.cpp).
  const bool formation_error_bounded = err < 0.45;
  CHECK(formation_error_bounded);
  const bool still_flying = lab.state() == "flying";
  CHECK(still_flying);
  // The loss shows in each drone's link quality (skeinctl status): the state rate under the
  // firmware's 10/s (20 % of it lost: ~8/s over a 2 s window; over three drones, a bound one of
  // them meets). (Replies lost stay 0 here: in flight the rc stream is the keepalive, so no
  // command that expects a reply is sent; a takeoff lost on the way is resent, not timed out.)
  const auto st = lab.status();
  double lowest_state_hz = 1e9;
  for (const auto& d : st["drones"]) {
    lowest_state_hz = std::min(lowest_state_hz, d["link_quality"].value("state_hz", 1e9));
  }
  INFO(st.dump());
  CHECK(lowest_state_hz < 9.5);

  REQUIRE(lab.ctl("stop") == 0);
  const bool landed_under_loss =
      lab.wait_state("idle", 90s) && wait_until([&] { return lab.all_landed_in_gt(); }, 30s);
  INFO("after stop, ground truth:\n"
       << lab.gt_summary() << "status: " << lab.status().dump() << "\nevents:\n"
       << skein::itest::slurp(lab.flight_dir() + "/events.csv"));
  CHECK(landed_under_loss);
}

TEST_CASE("faults: a follower reboots mid-flight and comes back, another never comes back") {
  Lab lab("natnet");
  fly_formed(lab);

  // ---- uav3 reboots, silent 5 s (> link_timeout_s 3 s), then answers again (landed, out of SDK)
  REQUIRE(fault("reboot uav3 5") == "ok");
  Watch w;
  const bool link_loss_detected = w.until(
      lab, [](const auto& s) { return field(s, "uav3", "link") == "lost"; }, 20s);
  INFO("status changes:\n" << w.trace() << "skeind:\n" << lab.daemon->err());
  CHECK(link_loss_detected);
  const bool relinked_and_landed = w.until(
      lab,
      [](const auto& s) {
        return field(s, "uav3", "link") == "ok" && field(s, "uav3", "flight") == "landed" &&
               retired(s, "uav3");
      },
      40s);
  INFO("uav3 at the end: " << drone_of(w.seen.back(), "uav3").dump());
  CHECK(relinked_and_landed);
  const bool others_flew_on = !w.ever([](const auto& s) {
    return field(s, "uav2", "mode") == "land" || retired(s, "uav2") ||
           s.value("state", "") == "landing";
  });
  CHECK(others_flew_on);
  // Bounded wait, not an instant read: the sim flushes its ground truth every 0.25 s. (This check
  // failed once in eight runs as an instant read, with skeind showing uav3 landed and its mocap
  // z at 1 mm; the root cause is not established, see the closing note of the session.)
  const bool uav3_landed_in_gt = wait_until([&] { return landed_in_gt(lab, "uav3"); }, 5s, 200ms);
  CHECK(uav3_landed_in_gt);

  // ---- uav2 reboots and stays silent longer than the test
  REQUIRE(fault("reboot uav2 1000") == "ok");
  Watch w2;
  const bool silent_loss_reported = w2.until(
      lab, [](const auto& s) { return field(s, "uav2", "link") == "lost" && retired(s, "uav2"); },
      20s);
  INFO("uav2: " << drone_of(w2.seen.back(), "uav2").dump());
  INFO("status changes:\n" << w2.trace());
  CHECK(silent_loss_reported);
  CHECK(lab.state() == "flying");  // the leader flies on alone

  const double sep = lab.min_separation();
  INFO("min separation over the flight: " << sep << " m (configured "
                                          << lab.cfg.safety.min_separation_m << " m)");
  const bool separation_kept = sep >= lab.cfg.safety.min_separation_m - 0.15;
  CHECK(separation_kept);

  REQUIRE(lab.ctl("stop") == 0);
  const bool rest_landed_at_stop =
      lab.wait_state("idle", 60s) && wait_until([&] { return landed_in_gt(lab, "uav1"); }, 20s);
  CHECK(rest_landed_at_stop);
  const auto s = lab.status();
  INFO(s.dump());
  const bool loss_still_reported = field(s, "uav2", "link") == "lost";
  CHECK(loss_still_reported);
}

TEST_CASE(
    "faults: occlusion - a follower 0.3 s (ridden through), 2 s (lands), the leader (all land)") {
  Lab lab("natnet");
  fly_formed(lab);

  // ---- uav2 occluded 0.3 s: ridden through
  REQUIRE(fault("occlude uav2 0.3") == "ok");
  Watch w;
  w.for_(lab, 3s);
  const bool short_occlusion_ridden_through = !w.ever(
      [](const auto& s) { return field(s, "uav2", "mode") == "land" || retired(s, "uav2"); });
  INFO("status changes:\n" << w.trace());
  CHECK(short_occlusion_ridden_through);
  CHECK(field(lab.status(), "uav2", "flight") == "flying");

  // ---- uav3 occluded 2 s (> mocap_land_timeout_s 1.5 s): hovers, then lands; the rest go on
  REQUIRE(fault("occlude uav3 2") == "ok");
  Watch w3;
  const bool occluded_lands = w3.until(
      lab, [](const auto& s) { return field(s, "uav3", "mode") == "land"; }, 10s);
  INFO("status changes:\n" << w3.trace());
  CHECK(occluded_lands);
  const std::size_t first_hover =
      w3.first([](const auto& s) { return field(s, "uav3", "mode") == "hover"; });
  const std::size_t first_land =
      w3.first([](const auto& s) { return field(s, "uav3", "mode") == "land"; });
  const bool hovered_before_landing = first_hover < first_land;
  CHECK(hovered_before_landing);
  CHECK(field(w3.seen.back(), "uav3", "reason") == "mocap_lost");
  CHECK(wait_until([&] { return landed_in_gt(lab, "uav3"); }, 20s));
  const auto s = lab.status();
  const bool formation_goes_on =
      s.value("state", "") == "flying" && field(s, "uav2", "mode") == "form" && !retired(s, "uav2");
  INFO(s.dump());
  CHECK(formation_goes_on);

  // ---- the leader occluded (long): every drone holds, then the fleet lands
  REQUIRE(fault("occlude uav1 30") == "ok");
  Watch wl;
  const bool fleet_landed = wl.until(
      lab, [](const auto& s) { return s.value("state", "") == "idle"; }, 60s);
  const std::size_t first_hold =
      wl.first([](const auto& s) { return s.value("state", "") == "holding"; });
  const std::size_t first_landing =
      wl.first([](const auto& s) { return s.value("state", "") == "landing"; });
  const bool leader_lost_holds_first = first_hold < first_landing && first_hold < wl.seen.size() &&
                                       field(wl.seen[first_hold], "uav2", "mode") == "hold";
  INFO("status changes:\n" << wl.trace());
  CHECK(leader_lost_holds_first);
  CHECK(fleet_landed);
  CHECK(wait_until([&] { return lab.all_landed_in_gt(); }, 20s));
}

TEST_CASE(
    "faults: battery floor on a follower (it lands, the rest re-form), then a long mocap stall") {
  Lab lab("natnet");
  fly_formed(lab);

  // ---- uav3's battery at 10 % (below safety.battery_floor_pct 15)
  REQUIRE(fault("battery uav3 10") == "ok");
  Watch w;
  const bool battery_drone_lands = w.until(
      lab,
      [](const auto& s) { return retired(s, "uav3") && field(s, "uav3", "flight") == "landed"; },
      30s);
  INFO("uav3: " << drone_of(w.seen.back(), "uav3").dump());
  INFO("status changes:\n" << w.trace());
  CHECK(battery_drone_lands);
  CHECK(wait_until([&] { return landed_in_gt(lab, "uav3"); }, 20s));
  const bool others_not_landed =
      !w.ever([](const auto& s) { return retired(s, "uav2") || s.value("state", "") != "flying"; });
  CHECK(others_not_landed);
  const double t0 = gt_now(lab);
  std::this_thread::sleep_for(4s);
  const double err = slot_error_over(lab, lab.cfg.default_formation, {"uav2"}, t0, gt_now(lab));
  INFO("uav2 slot error over 4 s after uav3 landed: " << err << " m");
  const bool rest_reformed = err < 0.25;
  CHECK(rest_reformed);

  // ---- the mocap stream stalls (long): every drone holds or hovers, then all land
  const double stall_t = gt_now(lab);
  REQUIRE(fault("stall 30") == "ok");
  Watch ws;
  const bool landed_after_stall = ws.until(
      lab, [](const auto& s) { return s.value("state", "") == "idle"; }, 60s);
  INFO("status changes:\n" << ws.trace());
  CHECK(landed_after_stall);
  const std::size_t first_held = ws.first([](const auto& s) {
    return field(s, "uav1", "mode") == "hover" || field(s, "uav1", "mode") == "hold";
  });
  const std::size_t first_land = ws.first([](const auto& s) {
    return field(s, "uav1", "mode") == "land" || field(s, "uav2", "mode") == "land";
  });
  const bool stall_holds_before_landing = first_held < first_land && first_held < ws.seen.size() &&
                                          (field(ws.seen[first_held], "uav2", "mode") == "hover" ||
                                           field(ws.seen[first_held], "uav2", "mode") == "hold");
  CHECK(stall_holds_before_landing);
  CHECK(wait_until([&] { return lab.all_landed_in_gt(); }, 20s));
  for (const char* d : {"uav1", "uav2"}) {
    const Motion m = motion_over(lab, d, stall_t, gt_now(lab));
    INFO(d << " from the stall to the ground: drift " << m.max_drift << " m, fastest sink "
           << m.max_sink << " m/s");
    const bool stayed_put_while_blind = m.max_drift < 0.6 && m.max_sink < 1.0;
    CHECK(stayed_put_while_blind);
  }
}

TEST_CASE(
    "faults: skeind SIGKILLed mid-flight, a new skeind holds the airborne drones and lands them") {
  Lab lab("natnet");
  fly_formed(lab);
  const double kill_t = gt_now(lab);
  lab.daemon->signal(SIGKILL);
  REQUIRE(lab.daemon->wait_exit(10s) == 128 + SIGKILL);

  // As systemd would restart it: the same command line (config, socket, log directory).
  lab.daemon = std::make_unique<Process>(
      std::vector<std::string>{skein::itest::kBin + "/skeind", "--config", lab.cfg_path, "--socket",
                               lab.sock(), "--log-dir", lab.dir / "flights"},
      lab.dir / "skeind2.out", lab.dir / "skeind2.err");
  Watch w;
  const bool strays_landed = w.until(
      lab,
      [&](const nlohmann::json& s) {
        if (!s.contains("drones") || s["drones"].size() != lab.cfg.drones.size()) return false;
        for (const auto& d : s["drones"])
          if (d.value("flight", "") != "landed" || d.value("link", "") != "ok") return false;
        return lab.all_landed_in_gt();  // the status says "landed" before the first state
      },
      90s);
  INFO("status changes:\n" << w.trace() << "new skeind:\n" << lab.daemon->err());
  CHECK(strays_landed);
  const bool found_airborne_and_held = w.ever([](const auto& s) {
    for (const char* d : {"uav1", "uav2", "uav3"})
      if (field(s, d, "mode") != "hold" || field(s, d, "reason") != "stray") return false;
    return true;
  });
  CHECK(found_airborne_and_held);
  CHECK(wait_until([&] { return lab.all_landed_in_gt(); }, 20s));
  for (const auto& d : lab.cfg.drones) {
    const Motion m = motion_over(lab, d.name, kill_t, gt_now(lab));
    INFO(d.name << " from the kill to the ground: drift " << m.max_drift << " m, fastest sink "
                << m.max_sink << " m/s over " << m.rows << " rows");
    const bool no_drop_no_fly_off = m.rows > 0 && m.max_drift < 0.6 && m.max_sink < 1.0;
    CHECK(no_drop_no_fly_off);
  }
  CHECK(lab.state() == "idle");
}
