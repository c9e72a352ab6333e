// Reader: the typed-read helpers other parts (skein-sim's `sim:` section) reuse.
#include "test_loader_helpers.hpp"

using namespace skein::config;
using namespace skein::config::test;

TEST_CASE("Reader reads a section the way the loader does, with positions") {
  const std::string text = "sim:\n  physics_hz: 0\n  noise_m: 0.001\n  nois_m: 1\n  up: x\n";
  const YAML::Node root = YAML::Load(text);
  const YAML::Node sim = root["sim"];
  Reader r("sim.yaml");
  REQUIRE(r.check_map(sim, "sim", {"physics_hz", "noise_m", "up", "latency_s"}));
  double hz = 400, noise = 0, latency = 0.25;
  REQUIRE_FALSE(r.get_double(sim, "sim", "physics_hz", hz, Range::positive()));
  CHECK(hz == 400);  // unchanged on error
  CHECK(r.get_double(sim, "sim", "noise_m", noise, Range::non_negative()));
  CHECK(noise == 0.001);
  CHECK_FALSE(r.get_double(sim, "sim", "latency_s", latency));  // absent: default kept
  CHECK(latency == 0.25);
  skein::core::UpAxis up = skein::core::UpAxis::Z;
  CHECK_FALSE(r.get_enum(sim, "sim", "up", up,
                         {{"z", skein::core::UpAxis::Z}, {"y", skein::core::UpAxis::Y}}));
  double required = 0;
  CHECK_FALSE(r.get_double(sim, "sim", "gravity", required, Range::any(), true));

  const auto& e = r.errors();
  REQUIRE(e.size() == 4);
  const Position hz_at = position_of(text, "physics_hz: 0", "0");
  CHECK(e[0].path == "sim.nois_m");  // unknown key, from check_map
  CHECK(e[0].message.find("did you mean 'noise_m'") != std::string::npos);
  CHECK(e[1].path == "sim.physics_hz");
  CHECK(e[1].line == hz_at.line);
  CHECK(e[1].column == hz_at.column);
  CHECK(e[1].message.find("> 0") != std::string::npos);
  CHECK(e[2].path == "sim.up");
  CHECK(e[2].message.find("z|y") != std::string::npos);
  CHECK(e[3].path == "sim.gravity");
  CHECK(e[3].message.find("required") != std::string::npos);
  const Position map_at = position_of(text, "  physics_hz", "physics_hz");
  CHECK(e[3].line == map_at.line);  // reported at the map that lacks it
  CHECK(e[3].file == "sim.yaml");
}

TEST_CASE("Range describes its rule") {
  CHECK(Range::positive().describe() == "> 0");
  CHECK(Range::non_negative().describe() == ">= 0");
  CHECK(Range::open(0, 1).describe() == "in (0, 1)");
  CHECK(Range::port().describe() == "in [1, 65535]");
  CHECK(Range::open_closed(0, 100).describe() == "in (0, 100]");
  CHECK(Range::open(0, 1).contains(0.5));
  CHECK_FALSE(Range::open(0, 1).contains(1.0));
  CHECK_FALSE(Range::open(0, 1).contains(0.0));
  CHECK(Range::closed(0, 1).contains(1.0));
  CHECK_FALSE(Range::any().contains(std::nan("")));
}

TEST_CASE("paths and IPv4 checks") {
  CHECK(join_path("", "leader") == "leader");
  CHECK(join_path(index_path("drones", 1), "ip") == "drones[1].ip");
  CHECK(is_ipv4("10.1.1.198"));
  CHECK_FALSE(is_ipv4("10.1.1"));
  CHECK_FALSE(is_ipv4("10.1.1.256"));
  CHECK_FALSE(is_ipv4("localhost"));
}
