// FlightLogger: records -> CSV files, failures reported and counted, a full ring counted.
#include <stdlib.h>
#include <unistd.h>
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "skein/daemon/flight_log.hpp"

namespace fs = std::filesystem;
using namespace skein::daemon;

namespace {

struct TempDir {
  fs::path path;
  TempDir() {
    char tmpl[] = "/tmp/skein-flightlog-XXXXXX";
    REQUIRE(::mkdtemp(tmpl) != nullptr);
    path = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

std::vector<std::string> lines_of(const fs::path& p) {
  std::ifstream in(p);
  std::vector<std::string> out;
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

FlightLogNames names() {
  FlightLogNames n;
  n.drones = {"uav1", "uav2"};
  n.fleet_state = [](std::uint8_t v) { return v == 2 ? std::string("flying") : std::string(); };
  n.drone_mode = [](std::uint8_t v) { return v == 1 ? std::string("follow") : std::string(); };
  return n;
}

LogRecord tick_record(std::int64_t t_ns, std::uint32_t tick, std::uint16_t drone) {
  LogRecord r;
  r.type = LogRecord::Type::tick;
  r.t_ns = t_ns;
  r.tick = tick;
  r.drone = drone;
  r.fleet_state = static_cast<skein::core::FleetState>(2);
  DroneRecord& d = r.record;
  d.mode = static_cast<skein::core::DroneMode>(1);
  d.pose_ok = true;
  d.position[0] = 1.25;
  d.position[1] = -0.5;
  d.position[2] = 1.0;
  d.yaw = 0.125;
  d.setpoint[0] = 1.5;
  d.setpoint[1] = -0.75;
  d.setpoint[2] = 1.0;
  d.setpoint_yaw = 0.25;
  d.formation_error = 0.0625;
  d.rc[0] = 10;
  d.rc[1] = -20;
  d.rc[2] = 0;
  d.rc[3] = 100;
  return r;
}

}  // namespace

TEST_CASE("flight log: records become ticks/events/timing CSV rows in a per-flight directory") {
  TempDir tmp;
  const fs::path root = tmp.path / "flights";  // missing: created
  FlightLogOptions o;
  o.directory = root.string();
  o.capacity = 64;
  FlightLogger log(o, names());

  const std::int64_t t0 = 1'000'000'000;
  auto dir = log.begin_flight(t0);
  REQUIRE(dir);
  CHECK(fs::path(*dir).parent_path() == root);
  const std::string leaf = fs::path(*dir).filename().string();
  // <YYYYmmdd-HHMMSS>-1
  REQUIRE(leaf.size() == 17);
  CHECK(leaf[8] == '-');
  CHECK(leaf.substr(15) == "-1");
  CHECK(log.current_flight() == *dir);

  CHECK(log.push(tick_record(t0 + 20'000'000, 7, 1)));
  LogRecord unknown_drone = tick_record(t0 + 40'000'000, 8, 9);
  unknown_drone.fleet_state = static_cast<skein::core::FleetState>(5);  // no name: the number
  unknown_drone.record.mode = static_cast<skein::core::DroneMode>(0);
  unknown_drone.record.pose_ok = false;
  CHECK(log.push(unknown_drone));

  LogRecord ev;
  ev.type = LogRecord::Type::event;
  ev.t_ns = t0 + 500'000'000;
  ev.drone = 0;
  ev.event = LogRecord::Event{};
  set_field(ev.event.kind, "mocap_lost");
  set_field(ev.event.text, "no pose for 0.31 s, \"hover\"");
  CHECK(log.push(ev));
  LogRecord fleet_ev;
  fleet_ev.type = LogRecord::Type::event;
  fleet_ev.t_ns = t0;
  fleet_ev.drone = kFleetEvent;
  fleet_ev.event = LogRecord::Event{};
  set_field(fleet_ev.event.kind, "start");
  set_field(fleet_ev.event.text, "formation v");
  CHECK(log.push(fleet_ev));

  LogRecord tm;
  tm.type = LogRecord::Type::timing;
  tm.t_ns = t0 + 20'000'000;
  tm.tick = 7;
  tm.timing = LogRecord::Timing{12'345, 800, true, 7'000'000'123};
  CHECK(log.push(tm));

  log.end_flight();
  CHECK(log.current_flight().empty());

  const auto ticks = lines_of(fs::path(*dir) / "ticks.csv");
  REQUIRE(ticks.size() == 3);
  CHECK(ticks[0] ==
        "time,tick,drone,fleet_state,drone_mode,mocap_valid,x,y,z,yaw,sp_x,sp_y,sp_z,sp_yaw,"
        "formation_error,rc_a,rc_b,rc_c,rc_d,sp_ahead_s");
  CHECK(ticks[1] ==
        "0.020000,7,uav2,flying,follow,1,1.2500,-0.5000,1.0000,0.1250,1.5000,-0.7500,1.0000,"
        "0.2500,0.0625,10,-20,0,100,0.000");
  CHECK(ticks[2].rfind("0.040000,8,9,5,0,0,", 0) == 0);

  const auto events = lines_of(fs::path(*dir) / "events.csv");
  REQUIRE(events.size() == 3);
  CHECK(events[0] == "time,drone,kind,text");
  CHECK(events[1] == "0.500000,uav1,mocap_lost,\"no pose for 0.31 s, \"\"hover\"\"\"");
  CHECK(events[2] == "0.000000,-,start,formation v");

  const auto timing = lines_of(fs::path(*dir) / "timing.csv");
  REQUIRE(timing.size() == 2);
  CHECK(timing[0] == "time,tick,lateness_us,compute_us,overrun,remote_capture_ns");
  CHECK(timing[1] == "0.020000,7,12.345,0.800,1,7000000123");

  const FlightLogStats s = log.stats();
  CHECK(s.written == 5);
  CHECK(s.dropped_full == 0);
  CHECK(s.dropped_io == 0);
  CHECK(s.io_errors == 0);
  CHECK(s.flights == 1);
}

TEST_CASE("flight log: each flight gets its own directory, records between flights are discarded") {
  TempDir tmp;
  FlightLogOptions o;
  o.directory = tmp.path.string();
  o.capacity = 16;
  o.writer_thread = false;
  FlightLogger log(o, names());
  CHECK(log.push(tick_record(0, 1, 0)));  // before any flight
  auto a = log.begin_flight(0);
  REQUIRE(a);
  CHECK(log.push(tick_record(1, 2, 0)));
  log.end_flight();
  CHECK(log.push(tick_record(2, 3, 0)));  // between flights
  auto b = log.begin_flight(0);
  REQUIRE(b);
  CHECK(*a != *b);
  CHECK(fs::path(*b).filename().string().substr(15) == "-2");
  CHECK(log.push(tick_record(3, 4, 0)));
  log.flush();
  CHECK(lines_of(fs::path(*a) / "ticks.csv").size() == 2);
  CHECK(lines_of(fs::path(*b) / "ticks.csv").size() == 2);
  const FlightLogStats s = log.stats();
  CHECK(s.discarded_idle == 2);
  CHECK(s.written == 2);
  CHECK(s.flights == 2);
}

TEST_CASE("flight log: a full ring refuses the push and counts the drop") {
  TempDir tmp;
  FlightLogOptions o;
  o.directory = tmp.path.string();
  o.capacity = 8;
  o.writer_thread = false;  // nothing drains until flush(): the fill level is exact
  FlightLogger log(o, names());
  auto dir = log.begin_flight(0);
  REQUIRE(dir);
  int accepted = 0;
  for (std::uint32_t i = 0; i < 20; ++i) accepted += log.push(tick_record(i, i, 0)) ? 1 : 0;
  CHECK(accepted == 8);
  CHECK(log.stats().dropped_full == 12);
  log.flush();
  CHECK(log.stats().written == 8);
  CHECK(log.push(tick_record(21, 21, 0)));  // room again after the drain
  log.end_flight();
  CHECK(lines_of(fs::path(*dir) / "ticks.csv").size() == 10);  // header + 9
}

TEST_CASE("flight log: tick_every keeps every N-th tick's drone rows, all events and timing") {
  TempDir tmp;
  FlightLogOptions o;
  o.directory = tmp.path.string();
  o.capacity = 64;
  o.tick_every = 5;
  o.writer_thread = false;  // the ring's fill level is exact: left-out rows take no slot
  FlightLogger log(o, names());
  auto dir = log.begin_flight(0);
  REQUIRE(dir);
  for (std::uint32_t tick = 1; tick <= 20; ++tick) {
    for (std::uint16_t d = 0; d < 2; ++d) CHECK(log.push(tick_record(tick, tick, d)));
    LogRecord t;
    t.type = LogRecord::Type::timing;
    t.t_ns = tick;
    t.tick = tick;
    t.timing = LogRecord::Timing{0, 0, false, 0};  // the union's member set, as the loop sets it
    CHECK(log.push(t));
  }
  LogRecord e;
  e.type = LogRecord::Type::event;
  e.tick = 3;  // not a kept tick: events are never left out
  e.drone = 1;
  set_field(e.event.kind, "state");
  set_field(e.event.text, "hover");
  CHECK(log.push(e));
  CHECK(log.stats().dropped_full == 0);
  CHECK(log.stats().decimated == 32);  // 2 drones x 16 of the 20 ticks
  log.end_flight();
  const auto ticks = lines_of(fs::path(*dir) / "ticks.csv");
  REQUIRE(ticks.size() == 1 + 8);  // ticks 5, 10, 15, 20, two drones each
  CHECK(ticks[1].find(",5,uav1,") != std::string::npos);
  CHECK(ticks[8].find(",20,uav2,") != std::string::npos);
  CHECK(lines_of(fs::path(*dir) / "timing.csv").size() == 1 + 20);
  CHECK(lines_of(fs::path(*dir) / "events.csv").size() == 1 + 1);
}

TEST_CASE("flight log: an unwritable directory is reported, pushes still succeed and are counted") {
  TempDir tmp;
  const fs::path file = tmp.path / "plain-file";
  { std::ofstream(file) << "not a directory"; }
  FlightLogOptions o;
  o.directory = (file / "flights").string();  // a path under a file: ENOTDIR, even for root
  o.capacity = 8;
  FlightLogger log(o, names());
  CHECK_FALSE(log.begin_flight());
  CHECK(log.current_flight().empty());
  CHECK(log.stats().io_errors == 1);
  // The writer keeps draining, so pushes keep being accepted (and dropped as failed).
  for (std::uint32_t i = 0; i < 5; ++i) CHECK(log.push(tick_record(i, i, 0)));
  log.flush();
  const FlightLogStats s = log.stats();
  CHECK(s.dropped_io == 5);
  CHECK(s.written == 0);
  CHECK(s.io_errors == 1);
  log.end_flight();
  CHECK_FALSE(fs::exists(file / "flights"));
}

TEST_CASE("flight log: a write error (full disk) is reported and the flight's records dropped") {
  TempDir tmp;
  FlightLogOptions o;
  o.directory = tmp.path.string();
  o.capacity = 16;
  o.writer_thread = false;
  o.open_file = [](const std::string& path) {
    // ticks.csv lands on /dev/full (every write fails with ENOSPC); the others are real files.
    return std::fopen(path.ends_with("ticks.csv") ? "/dev/full" : path.c_str(), "w");
  };
  FlightLogger log(o, names());
  auto dir = log.begin_flight(0);
  REQUIRE(dir);  // opening works; the failure shows at the first flush
  for (std::uint32_t i = 0; i < 3; ++i) CHECK(log.push(tick_record(i, i, 0)));
  log.flush();
  FlightLogStats s = log.stats();
  CHECK(s.io_errors == 1);
  CHECK(s.written == 0);
  CHECK(s.dropped_io == 3);
  for (std::uint32_t i = 0; i < 4; ++i) CHECK(log.push(tick_record(i, i, 0)));
  log.end_flight();
  s = log.stats();
  CHECK(s.dropped_io == 7);
  CHECK(s.io_errors == 1);  // reported once, not per record
}

TEST_CASE("flight log: the destructor writes what is still in the ring") {
  TempDir tmp;
  std::string dir;
  {
    FlightLogOptions o;
    o.directory = tmp.path.string();
    o.capacity = 16;
    o.writer_thread = false;
    FlightLogger log(o, names());
    auto d = log.begin_flight(0);
    REQUIRE(d);
    dir = *d;
    CHECK(log.push(tick_record(1, 1, 1)));
    CHECK(log.push(tick_record(2, 2, 1)));
  }
  CHECK(lines_of(fs::path(dir) / "ticks.csv").size() == 3);
}

TEST_CASE("flight log: disabled logging opens nothing and discards records") {
  TempDir tmp;
  FlightLogOptions o;
  o.directory = (tmp.path / "never").string();
  o.enabled = false;
  o.writer_thread = false;
  FlightLogger log(o, names());
  CHECK_FALSE(log.begin_flight());
  CHECK(log.push(tick_record(1, 1, 1)));
  log.flush();
  CHECK(log.stats().discarded_idle == 1);
  CHECK(log.stats().io_errors == 0);
  CHECK_FALSE(fs::exists(tmp.path / "never"));
}
