// `status` for a large fleet: the drone filter and paging, as parsed from a request line, applied
// to the status JSON (daemon/status.hpp StatusQuery, select_drones), and through the socket for a
// 1000-drone status (the whole reply arrives; errors name what is wrong). Sockets: Unix sockets in
// fresh /tmp/skein-ctl-* dirs.
#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "skein/daemon/control_socket.hpp"
#include "skein/daemon/ctl_client.hpp"
#include "skein/daemon/status.hpp"
#include "socket_client.hpp"

using namespace skein::daemon;
using nlohmann::json;

namespace {

json fleet_status(std::size_t n) {
  Status s;
  s.state = "flying";
  for (std::size_t i = 0; i < n; ++i) {
    DroneStatus d;
    d.name = "uav" + std::to_string(i + 1);
    d.role = i == 0 ? "leader" : "follower";
    d.battery = static_cast<int>(i % 100);
    d.position = {0.5 * static_cast<double>(i), 0, 1};
    s.drones.push_back(d);
  }
  return to_json(s);
}

std::vector<std::string> names_of(const json& st) {
  std::vector<std::string> out;
  for (const json& d : st["drones"]) out.push_back(d["name"].get<std::string>());
  return out;
}

StatusQuery query_of(std::string_view line) {
  auto r = parse_request(line);
  INFO(line);
  if (auto* e = std::get_if<std::string>(&r)) FAIL("unexpected error: " << *e);
  const ParsedRequest& p = std::get<ParsedRequest>(r);
  CHECK(p.kind == ParsedRequest::Kind::status);
  return p.status;
}

// The reply line as it came (its size is the figure).
std::string ask_raw(skein::test::Client& c, const std::string& req) {
  c.send_raw(req + "\n");
  return c.line();
}

std::string parse_error(std::string_view line) {
  auto r = parse_request(line);
  INFO(line);
  REQUIRE(std::holds_alternative<std::string>(r));
  return std::get<std::string>(r);
}

}  // namespace

TEST_CASE("status request: drones, offset and limit parse, bad values are named") {
  const StatusQuery all = query_of(R"({"cmd":"status"})");
  CHECK_FALSE(all.selects());
  const StatusQuery q = query_of(R"({"cmd":"status","drones":"uav7,uav2","offset":3,"limit":50})");
  CHECK(q.names == std::vector<std::string>{"uav7", "uav2"});
  CHECK(q.offset == 3);
  CHECK(q.limit == 50);
  // A long list stays on the socket's side: no OpRequest field limits it.
  std::string many;
  for (int i = 1; i <= 300; ++i) many += (i > 1 ? "," : "") + ("uav" + std::to_string(i));
  CHECK(query_of(R"({"cmd":"status","drones":")" + many + "\"}").names.size() == 300);

  CHECK(parse_error(R"({"cmd":"status","limit":0})") == "field 'limit' must be at least 1");
  CHECK(parse_error(R"({"cmd":"status","offset":-1})") ==
        "field 'offset' must be a non-negative integer, got -1");
  CHECK(parse_error(R"({"cmd":"status","limit":2.5})") ==
        "field 'limit' must be a non-negative integer, got 2.5");
  CHECK(parse_error(R"({"cmd":"status","offset":"2"})") ==
        "field 'offset' must be a non-negative integer, got string");
  CHECK(parse_error(R"({"cmd":"status","drones":"uav1,,uav2"})") ==
        "field 'drones' has an empty name (a list is \"uav1,uav2\")");
  CHECK(parse_error(R"({"cmd":"status","drones":""})").find("empty name") != std::string::npos);
  CHECK(parse_error(R"({"cmd":"status","page":1})") ==
        "unexpected field \"page\" for cmd 'status'");
}

TEST_CASE("status select: named drones in the fleet's order, then a page of them") {
  json st = fleet_status(1000);
  StatusQuery q;
  q.names = {"uav900", "uav3", "uav1000"};
  REQUIRE(select_drones(st, q).empty());
  CHECK(names_of(st) == std::vector<std::string>{"uav3", "uav900", "uav1000"});
  CHECK(st["drones"][1]["position"][0] == 449.5);  // the drone's own object, unchanged
  CHECK(st["page"] == json{{"total", 3}, {"offset", 0}, {"returned", 3}});

  st = fleet_status(1000);
  q = {};
  q.offset = 990;
  q.limit = 25;
  REQUIRE(select_drones(st, q).empty());
  REQUIRE(st["drones"].size() == 10);
  CHECK(st["drones"][0]["name"] == "uav991");
  CHECK(st["drones"][9]["name"] == "uav1000");
  CHECK(st["page"] == json{{"total", 1000}, {"offset", 990}, {"returned", 10}});

  // Pages of 100 cover the fleet once, in order.
  std::vector<std::string> seen;
  for (std::size_t off = 0; off < 1000; off += 100) {
    json p = fleet_status(1000);
    StatusQuery pq;
    pq.offset = off;
    pq.limit = 100;
    REQUIRE(select_drones(p, pq).empty());
    for (const std::string& n : names_of(p)) seen.push_back(n);
  }
  REQUIRE(seen.size() == 1000);
  CHECK(seen.front() == "uav1");
  CHECK(seen[499] == "uav500");
  CHECK(seen.back() == "uav1000");

  // The end of the list is a valid (empty) page; past it is an error.
  st = fleet_status(10);
  q = {};
  q.offset = 10;
  REQUIRE(select_drones(st, q).empty());
  CHECK(st["drones"].empty());
}

TEST_CASE("status select: an unknown drone or an offset past the end is refused, unchanged") {
  const json before = fleet_status(20);
  json st = before;
  StatusQuery q;
  q.names = {"uav2", "uav21"};
  CHECK(select_drones(st, q) == "unknown drone 'uav21' (the fleet has 20 drones)");
  CHECK(st == before);
  q = {};
  q.names = {"uav2", "uav3"};
  q.offset = 3;
  CHECK(select_drones(st, q) == "offset 3 is past the last drone (2 selected)");
  CHECK(st == before);
  json bad = json::object();
  CHECK(select_drones(bad, q) == "status has no drone list");
}

TEST_CASE("status select: the table says which page it shows") {
  json st = fleet_status(50);
  StatusQuery q;
  q.offset = 40;
  q.limit = 5;
  REQUIRE(select_drones(st, q).empty());
  const std::string t = format_status_table(st);
  CHECK(t.find("page: 5 drones from #40 of 50 selected") != std::string::npos);
  CHECK(t.find("uav41 ") != std::string::npos);
  CHECK(t.find("uav40 ") == std::string::npos);
  CHECK(t.find("uav46 ") == std::string::npos);
}

TEST_CASE("skeinctl status request: --drone lists join, paging only when asked") {
  using skein::daemon::ctl::status_request;
  CHECK(status_request({}, 0, 0) == json{{"cmd", "status"}});
  CHECK(status_request({"uav1", "uav5,uav6"}, 20, 10) ==
        json{{"cmd", "status"}, {"drones", "uav1,uav5,uav6"}, {"offset", 20}, {"limit", 10}});
}

TEST_CASE("control socket: a 1000-drone status arrives whole, filter and page errors are named") {
  skein::test::TempDir tmp;
  const std::string path = (tmp.path / "skeind.sock").string();
  skein::rt::SpscRing<OpRequest> to_loop{8};
  skein::rt::SpscRing<OpReply> from_loop{8};
  ControlSocketOptions o;
  o.path = path;
  const json fleet = fleet_status(1000);
  ControlSocket cs(
      o, to_loop, from_loop, [&] { return fleet; }, [] { return ReloadOutcome{}; });
  cs.start();
  skein::test::Client c(path);

  const std::string whole = ask_raw(c, R"({"cmd":"status"})");
  const json r = json::parse(whole);
  REQUIRE(r["ok"] == true);
  REQUIRE(r["status"]["drones"].size() == 1000);
  CHECK(r["status"]["drones"][999]["name"] == "uav1000");
  CHECK_FALSE(r["status"].contains("page"));
  CHECK(whole.size() > 100000);  // far over one read: the reply is a line, never cut

  json p = c.ask(R"({"cmd":"status","drones":"uav10,uav20"})");
  REQUIRE(p["ok"] == true);
  CHECK(names_of(p["status"]) == std::vector<std::string>{"uav10", "uav20"});
  CHECK(p["status"]["counters"].contains("control_bad_request"));  // still the whole status
  p = c.ask(R"({"cmd":"status","offset":100,"limit":50})");
  REQUIRE(p["status"]["drones"].size() == 50);
  CHECK(p["status"]["drones"][0]["name"] == "uav101");
  CHECK(ask_raw(c, R"({"cmd":"status","limit":50})").size() * 10 < whole.size());

  p = c.ask(R"({"cmd":"status","drones":"uav1,uav1001"})");
  CHECK(p["ok"] == false);
  CHECK(p["error"] == "status: unknown drone 'uav1001' (the fleet has 1000 drones)");
  p = c.ask(R"({"cmd":"status","offset":1001})");
  CHECK(p["error"] == "status: offset 1001 is past the last drone (1000 selected)");
  p = c.ask(R"({"cmd":"status","limit":0})");
  CHECK(p["error"] == "field 'limit' must be at least 1");
  cs.stop();
}
