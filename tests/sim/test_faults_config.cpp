// Fault lines, scenario files and the `sim:` section: accepted forms and errors that name the
// problem (and file:line:col where there is a file).
#include <unistd.h>

#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <set>
#include <string>

#include "../config/test_loader_helpers.hpp"
#include "skein/sim/faults.hpp"
#include "skein/sim/sim_config.hpp"

using skein::sim::FaultKind;
using skein::sim::LossDirection;
using skein::sim::parse_fault;

TEST_CASE("fault lines parse into events") {
  std::string err;
  auto g = parse_fault("gust uav2 0 1.5 0 1.0", err);
  REQUIRE(g);
  CHECK(g->kind == FaultKind::gust);
  CHECK(g->drone == "uav2");
  CHECK(g->accel.y() == 1.5);
  CHECK(g->duration_s == 1.0);
  auto l = parse_fault("loss uav1 replies 0.3\n", err);
  REQUIRE(l);
  CHECK(l->direction == LossDirection::replies);
  CHECK(l->value == 0.3);
  auto rb = parse_fault("reboot uav3", err);
  REQUIRE(rb);
  CHECK(rb->duration_s == 3.0);
  auto s = parse_fault("stall 1.0", err);
  REQUIRE(s);
  CHECK(s->kind == FaultKind::stall);
  CHECK(s->drone.empty());
  auto b = parse_fault("battery uav1 10", err);
  REQUIRE(b);
  CHECK(b->value == 10);
  auto o = parse_fault("occlude uav2 2.0", err);
  REQUIRE(o);
  CHECK(o->kind == FaultKind::occlude);
}

TEST_CASE("bad fault lines name what is wrong") {
  std::string err;
  CHECK_FALSE(parse_fault("gust uav2 0 1.5 0", err));
  CHECK(err.find("<duration_s>") != std::string::npos);
  CHECK_FALSE(parse_fault("loss uav1 video 0.3", err));
  CHECK(err.find("'video'") != std::string::npos);
  CHECK_FALSE(parse_fault("loss uav1 state 1.5", err));
  CHECK(err.find("[0, 1]") != std::string::npos);
  CHECK_FALSE(parse_fault("occlude uav2 two", err));
  CHECK(err.find("'two' is not a number") != std::string::npos);
  CHECK_FALSE(parse_fault("stall -1", err));
  CHECK(err.find(">= 0") != std::string::npos);
  CHECK_FALSE(parse_fault("explode uav1", err));
  CHECK(err.find("unknown fault 'explode'") != std::string::npos);
  CHECK_FALSE(parse_fault("   ", err));
  CHECK_FALSE(parse_fault("gust uav2 nan 0 0 1", err));
}

TEST_CASE("scenario files load sorted, errors carry file:line:col") {
  const std::string path = std::string(SKEIN_BIN_DIR) + "/test_sim_scenario.yaml";
  {
    std::ofstream f(path);
    f << "events:\n  - {at: 2.0, do: \"stall 0.5\"}\n  - {at: 1.0, do: \"gust uav1 1 0 0 0.5\"}\n";
  }
  auto ev = skein::sim::load_scenario(path);
  REQUIRE(ev.size() == 2);
  CHECK(ev[0].kind == FaultKind::gust);
  CHECK(ev[0].at_s == 1.0);
  {
    std::ofstream f(path);
    f << "events:\n  - at: 1.0\n    do: \"gust uav1 1 0\"\n";
  }
  try {
    skein::sim::load_scenario(path);
    FAIL("expected an error");
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    CHECK(m.find(path + ":3:9:") != std::string::npos);
    CHECK(m.find("gust") != std::string::npos);
  }
  {
    std::ofstream f(path);
    f << "events:\n  - {at: 1.0, do: \"stall 1\", when: 3}\n";
  }
  CHECK_THROWS_WITH(skein::sim::load_scenario(path), Catch::Contains("unknown key 'when'"));
  CHECK_THROWS_WITH(skein::sim::load_scenario(path + ".missing"), Catch::Contains("cannot open"));
  std::remove(path.c_str());
}

TEST_CASE("the sim: section: defaults, values, and positioned errors") {
  using skein::core::UpAxis;
  auto d = skein::sim::parse_sim_settings(YAML::Node(), "x.yaml", UpAxis::Y);
  CHECK(d.up_axis == UpAxis::Y);
  CHECK(d.physics_hz == 200);
  auto s = skein::sim::parse_sim_settings(
      YAML::Load("physics_hz: 100\nauto_land_s: 3\ncontrol: 127.0.0.5:9999\n"
                 "dynamics: {delay_s: 0.2, tau_xy_s: 0.3}\nbattery: {drain_pct_per_s: 2}\n"),
      "x.yaml", UpAxis::Z);
  CHECK(s.physics_hz == 100);
  CHECK(s.tello.auto_land_s == 3);
  CHECK(s.control_ip == "127.0.0.5");
  CHECK(s.control_port == 9999);
  CHECK(s.dynamics.delay_s == 0.2);
  CHECK(s.dynamics.tau_xy_s == 0.3);
  CHECK(s.tello.battery_drain_pct_per_s == 2);

  try {
    skein::sim::parse_sim_settings(
        YAML::Load("physics_hz: 100\ndynamics:\n  tau_xy_s: -1\nnatnet_version: \"2.9\"\n"),
        "lab.yaml", UpAxis::Z);
    FAIL("expected errors");
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    CHECK(m.find("lab.yaml:3:13") != std::string::npos);
    CHECK(m.find("tau_xy_s") != std::string::npos);
    CHECK(m.find("natnet_version") != std::string::npos);  // every error, not just the first
  }
  CHECK_THROWS_WITH(skein::sim::parse_sim_settings(YAML::Load("phyiscs_hz: 100\n"), "f", UpAxis::Z),
                    Catch::Contains("phyiscs_hz"));
  CHECK_THROWS_WITH(
      skein::sim::parse_sim_settings(YAML::Load("control: 127.0.0.1\n"), "f", UpAxis::Z),
      Catch::Contains("IPV4:PORT"));
}

TEST_CASE("sim.firmware and sim.tello: values, defaults and positioned errors") {
  using skein::core::UpAxis;
  using skein::sim::Firmware;
  const auto d = skein::sim::parse_sim_settings(YAML::Node(), "x.yaml", UpAxis::Z);
  CHECK(d.tello.firmware == Firmware::realistic);  // the default
  const auto s = skein::sim::parse_sim_settings(
      YAML::Load("firmware: ideal\nseed: 7\nreboot_silent_s: 2\n"
                 "tello: {takeoff_min_s: 4, takeoff_max_s: 6, rapid_drop_p: 1,\n"
                 "        faults: {garbage: 0.5, not_joystick: 0.25}}\n"),
      "x.yaml", UpAxis::Z);
  CHECK(s.tello.firmware == Firmware::ideal);
  CHECK(s.tello.seed == 7);
  CHECK(s.tello.reboot_silent_s == 2);
  CHECK(s.tello.takeoff_min_s == 4);
  CHECK(s.tello.takeoff_max_s == 6);
  CHECK(s.tello.rapid_drop_p == 1);
  CHECK(s.tello.faults.garbage == 0.5);
  CHECK(s.tello.faults.not_joystick == 0.25);
  CHECK_THROWS_WITH(skein::sim::parse_sim_settings(YAML::Load("firmware: real\n"), "f", UpAxis::Z),
                    Catch::Contains("firmware"));
  CHECK_THROWS_WITH(
      skein::sim::parse_sim_settings(YAML::Load("tello: {faults: {garbage: 2}}\n"), "f", UpAxis::Z),
      Catch::Contains("sim.tello.faults.garbage"));
  CHECK_THROWS_WITH(
      skein::sim::parse_sim_settings(YAML::Load("tello: {takeoff_min_s: 8, takeoff_max_s: 6}\n"),
                                     "f", UpAxis::Z),
      Catch::Contains("takeoff_max_s must be >= takeoff_min_s"));
  CHECK_THROWS_WITH(skein::sim::parse_sim_settings(YAML::Load("tello: {lag: 1}\n"), "f", UpAxis::Z),
                    Catch::Contains("lag"));
}

TEST_CASE("the reply fault line: text with spaces, garbage, a count, errors") {
  std::string err;
  auto e = skein::sim::parse_fault("reply uav2 error Motor stop", err);
  REQUIRE(e);
  CHECK(e->kind == skein::sim::FaultKind::reply);
  CHECK(e->drone == "uav2");
  CHECK(e->text == "error Motor stop");
  CHECK(e->count == 1);
  e = skein::sim::parse_fault("reply uav1 garbage 3", err);
  REQUIRE(e);
  CHECK(e->text == "garbage");
  CHECK(e->count == 3);
  CHECK_FALSE(skein::sim::parse_fault("reply uav1", err));
  CHECK(err.find("reply: expected <drone> <text|garbage> [count]") != std::string::npos);
  CHECK_FALSE(skein::sim::parse_fault("reply uav1 error 0", err));
  CHECK(err.find("count") != std::string::npos);
}

TEST_CASE("config/sim.yaml loads, --drones N regenerates the lab") {
  auto c = skein::sim::load_sim_config(std::string(SKEIN_SOURCE_DIR) + "/config/sim.yaml");
  REQUIRE(c.lab.drones.size() == 3);
  CHECK(c.lab.drones[2].ip == "127.0.0.13");
  CHECK(c.lab.mocap.server_ip == "127.0.0.2");
  CHECK(c.lab.tello.command_local_port == 9889);
  skein::sim::set_drone_count(c.lab, 200);
  REQUIRE(c.lab.drones.size() == 200);
  CHECK(c.lab.drones[199].ip == "127.0.0.210");
  CHECK(c.lab.drones[199].name == "uav200");
  CHECK(c.lab.drones[199].body_id == 200);
  CHECK_THROWS_AS(skein::sim::set_drone_count(c.lab, 0), std::invalid_argument);
  // Past 240 the next /24 (sim::lab_drone_ip): every address distinct, loopback, host 11..250.
  skein::sim::set_drone_count(c.lab, 1024);
  REQUIRE(c.lab.drones.size() == 1024);
  CHECK(c.lab.drones[239].ip == "127.0.0.250");
  CHECK(c.lab.drones[240].ip == "127.0.1.11");
  CHECK(c.lab.drones[480].ip == "127.0.2.11");
  CHECK(c.lab.drones[999].ip == "127.0.4.50");
  CHECK(c.lab.drones[1023].ip == "127.0.4.74");
  std::set<std::string> ips;
  for (const auto& d : c.lab.drones) {
    INFO(d.name << " at " << d.ip);
    CHECK(skein::sim::is_loopback_ipv4(d.ip));
    const int host = std::stoi(d.ip.substr(d.ip.rfind('.') + 1));
    CHECK((host >= 11 && host <= 250));
    ips.insert(d.ip);
  }
  CHECK(ips.size() == 1024);
  CHECK(skein::sim::lab_drone_ip(1) == "127.0.0.11");
  CHECK_THROWS_WITH(skein::sim::lab_drone_ip(1025), "drone number 1025 is not in [1, 1024]");
  CHECK_THROWS_AS(skein::sim::lab_drone_ip(0), std::invalid_argument);
  CHECK_THROWS_WITH(skein::sim::set_drone_count(c.lab, 1025), "--drones must be in [1, 1024]");
}

TEST_CASE("drones_json (skein-sim --print-drones): every drone with its generated address") {
  auto c = skein::sim::load_sim_config(std::string(SKEIN_SOURCE_DIR) + "/config/sim.yaml");
  skein::sim::set_drone_count(c.lab, 300);
  const auto j = nlohmann::json::parse(skein::sim::drones_json(c.lab));
  REQUIRE(j.is_array());
  REQUIRE(j.size() == 300);
  for (std::size_t i = 0; i < j.size(); ++i) {
    INFO("drone " << i + 1);
    CHECK(j[i]["name"] == c.lab.drones[i].name);
    CHECK(j[i]["ip"] == skein::sim::lab_drone_ip(static_cast<int>(i) + 1));
    CHECK(j[i]["body_id"] == static_cast<int>(i) + 1);
    CHECK(j[i]["body_name"] == c.lab.drones[i].name);
    CHECK(j[i]["serial"] == "");
  }
  CHECK(j[240]["ip"] == "127.0.1.11");  // uav241: the second /24
  CHECK(j[299]["ip"] == "127.0.1.70");
  skein::config::Config empty;
  CHECK(skein::sim::drones_json(empty) == "[]");
}

TEST_CASE("load_sim_config reads the sim: section from the lab file itself") {
  // The lab loader keeps no YAML (config.hpp has no raw `sim:` node): skein-sim reads its section
  // from the same file, errors placed at file:line:col of that file.
  const std::string path = "/tmp/skein-sim-config-test-" + std::to_string(::getpid()) + ".yaml";
  const std::string lab = skein::config::test::kBase;
  { std::ofstream(path) << lab << "sim:\n  physics_hz: 400\n"; }
  const auto c = skein::sim::load_sim_config(path);
  CHECK(c.sim.physics_hz == 400);
  CHECK(c.lab.drones.size() == 3);
  { std::ofstream(path) << lab << "sim:\n  physics_hz: 400\n  phyiscs_hz: 1\n"; }
  const int line = 1 + static_cast<int>(std::count(lab.begin(), lab.end(), '\n')) + 2;
  CHECK_THROWS_WITH(
      skein::sim::load_sim_config(path),
      Catch::Contains(path + ":" + std::to_string(line) + ":") && Catch::Contains("phyiscs_hz"));
  std::remove(path.c_str());
}

TEST_CASE("the lab bring-up faults: dhcp, swap, hide/show, place, up_axis") {
  std::string err;
  auto d = parse_fault("dhcp uav2 127.0.0.42", err);
  REQUIRE(d);
  CHECK(d->kind == FaultKind::dhcp);
  CHECK(d->drone == "uav2");
  CHECK(d->text == "127.0.0.42");
  auto s = parse_fault("swap uav2 uav3", err);
  REQUIRE(s);
  CHECK(s->kind == FaultKind::swap);
  CHECK(s->drone == "uav2");
  CHECK(s->other == "uav3");
  auto h = parse_fault("hide uav1", err);
  REQUIRE(h);
  CHECK(h->kind == FaultKind::hide);
  CHECK(h->drone == "uav1");
  auto sh = parse_fault("show uav1", err);
  REQUIRE(sh);
  CHECK(sh->kind == FaultKind::show);
  auto p = parse_fault("place uav3 5.5 -1 0.4 90", err);
  REQUIRE(p);
  CHECK(p->kind == FaultKind::place);
  CHECK(p->position.x() == 5.5);
  CHECK(p->position.y() == -1.0);
  CHECK(p->position.z() == 0.4);
  REQUIRE(p->yaw_deg);
  CHECK(*p->yaw_deg == 90.0);
  auto p2 = parse_fault("place uav3 0 0 0", err);
  REQUIRE(p2);
  CHECK_FALSE(p2->yaw_deg);
  auto u = parse_fault("up_axis y", err);
  REQUIRE(u);
  CHECK(u->kind == FaultKind::up_axis);
  CHECK(u->up_axis == skein::core::UpAxis::Y);
  CHECK(u->drone.empty());
  auto uz = parse_fault("up_axis z", err);
  REQUIRE(uz);
  CHECK(uz->up_axis == skein::core::UpAxis::Z);
}

TEST_CASE("the lab bring-up faults: bad arguments name what is wrong") {
  std::string err;
  CHECK_FALSE(parse_fault("dhcp uav2 192.168.10.1", err));  // never a non-loopback address
  CHECK(err.find("'192.168.10.1' is not a loopback") != std::string::npos);
  CHECK_FALSE(parse_fault("dhcp uav2 127.0.0", err));
  CHECK(err.find("not a loopback IPv4") != std::string::npos);
  CHECK_FALSE(parse_fault("dhcp uav2", err));
  CHECK(err.find("dhcp: expected <drone> <ip>") != std::string::npos);
  CHECK_FALSE(parse_fault("swap uav2", err));
  CHECK(err.find("<droneA> <droneB>") != std::string::npos);
  CHECK_FALSE(parse_fault("swap uav2 uav2", err));
  CHECK(err.find("itself") != std::string::npos);
  CHECK_FALSE(parse_fault("hide", err));
  CHECK(err.find("hide: expected <drone>") != std::string::npos);
  CHECK_FALSE(parse_fault("show uav1 uav2", err));
  CHECK(err.find("show: expected <drone>") != std::string::npos);
  CHECK_FALSE(parse_fault("place uav1 1 2", err));
  CHECK(err.find("[yaw_deg]") != std::string::npos);
  CHECK_FALSE(parse_fault("place uav1 1 two 0", err));
  CHECK(err.find("'two' is not a number") != std::string::npos);
  CHECK_FALSE(parse_fault("place uav1 1 2 0 north", err));
  CHECK(err.find("'north' is not a number") != std::string::npos);
  CHECK_FALSE(parse_fault("up_axis x", err));
  CHECK(err.find("'x' is not y or z") != std::string::npos);
  CHECK_FALSE(parse_fault("up_axis", err));
  CHECK(err.find("up_axis: expected y|z") != std::string::npos);
  CHECK(skein::sim::is_loopback_ipv4("127.1.2.3"));
  CHECK_FALSE(skein::sim::is_loopback_ipv4("128.0.0.1"));
  CHECK_FALSE(skein::sim::is_loopback_ipv4("127.0.0.256"));
}

TEST_CASE("sim.access_point and sim.plain_tello: values, names checked, positioned errors") {
  const std::string path = "/tmp/skein-sim-ap-test-" + std::to_string(::getpid()) + ".yaml";
  const std::string lab = skein::config::test::kBase;
  const int sim_line = 1 + static_cast<int>(std::count(lab.begin(), lab.end(), '\n'));
  {
    std::ofstream(path) << lab
                        << "sim:\n  access_point: {uav2: 127.0.0.60}\n  plain_tello: [uav3]\n";
  }
  const auto c = skein::sim::load_sim_config(path);
  REQUIRE(c.sim.access_point.size() == 1);
  CHECK(c.sim.access_point[0].drone == "uav2");
  CHECK(c.sim.access_point[0].ip == "127.0.0.60");
  REQUIRE(c.sim.plain_tello.size() == 1);
  CHECK(c.sim.plain_tello[0].drone == "uav3");
  auto fails = [&](const std::string& sim, int line, const std::string& words) {
    { std::ofstream(path) << lab << "sim:\n" << sim; }
    CHECK_THROWS_WITH(skein::sim::load_sim_config(path),
                      Catch::Contains(path + ":" + std::to_string(sim_line + line) + ":") &&
                          Catch::Contains(words));
  };
  fails("  access_point: {uav9: 127.0.0.60}\n", 1, "sim.access_point.uav9: no drone named 'uav9'");
  fails("  access_point: {uav2: 192.168.10.1}\n", 1, "not a loopback IPv4 address");
  fails("  access_point: {uav2: 127.0.0.13}\n", 1, "is drone uav3's station address");
  fails("  access_point:\n    uav1: 127.0.0.60\n    uav2: 127.0.0.60\n", 3, "also uav1's");
  fails("  access_point: [uav2]\n", 1, "must be a map {drone: ip}");
  fails("  plain_tello: [uav1, uav7]\n", 1, "sim.plain_tello.uav7: no drone named 'uav7'");
  fails("  plain_tello: uav1\n", 1, "sim.plain_tello");
  // A serial-only drone is for the daemon's config: the sim binds every drone at its ip.
  std::string serial_only = lab;
  serial_only.replace(serial_only.find("{name: uav2, ip: 127.0.0.12,"),
                      std::string("{name: uav2, ip: 127.0.0.12,").size(),
                      "{name: uav2, serial: 0TQZKSIM000002,");
  serial_only.replace(serial_only.find("tello:\n"), 7, "tello:\n  discovery: [127.0.0.0/24]\n");
  { std::ofstream(path) << serial_only; }
  CHECK_THROWS_WITH(skein::sim::load_sim_config(path),
                    Catch::Contains("drones[1].ip") && Catch::Contains("every drone's address"));
  std::remove(path.c_str());
}
