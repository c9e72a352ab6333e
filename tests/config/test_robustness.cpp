// Syntax errors, several errors at once, and arbitrary damage: always errors, never a crash.
#include <random>

#include "test_loader_helpers.hpp"

using namespace skein::config;
using namespace skein::config::test;

TEST_CASE("a YAML syntax error is one error at its position") {
  const std::string text = edit(kBase, "  rate_hz: 50", "  rate_hz: 50: 60");
  const LoadResult r = load_config_string(text, "syntax.yaml");
  REQUIRE_FALSE(r.ok());
  REQUIRE(r.errors.size() == 1);
  const Position p = position_of(text, "rate_hz: 50: 60", ": 60");
  CHECK(r.errors[0].line == p.line);
  CHECK(r.errors[0].column == p.column);
  CHECK(r.errors[0].path.empty());
  CHECK(r.errors[0].message.find("YAML syntax error") != std::string::npos);
}

TEST_CASE("an unclosed flow list is a syntax error, not a crash") {
  const LoadResult r = load_config_string(edit(kBase, "radius: 1.0, speed: 0.5}", "radius: [1.0"));
  REQUIRE(r.errors.size() == 1);
  CHECK(r.errors[0].line > 0);
  CHECK(r.errors[0].message.find("YAML syntax error") != std::string::npos);
}

TEST_CASE("a file with several errors reports all of them") {
  std::string text = edit(kBase, "  rate_hz: 50", "  rate_hz: -1");  // range
  text = edit(text, "ip: 127.0.0.12", "ip: 127.0.0.999");            // IPv4
  text = edit(text, "leader: uav1", "leader: uav7");                 // reference
  text = edit(text, "kd: 30", "kdx: 30");                            // unknown key
  text = edit(text, "protocol: natnet", "protocol: optitrack");      // enum
  const LoadResult r = load_config_string(text);
  REQUIRE_FALSE(r.ok());
  for (const char* path :
       {"loop.rate_hz", "drones[1].ip", "leader", "control.xy.kdx", "mocap.protocol"}) {
    INFO(path << "\n" << format_errors(r.errors));
    CHECK(errors_at(r, path).size() == 1);
  }
  // Each error is on its own line of the formatted text.
  const std::string all = format_errors(r.errors);
  CHECK(static_cast<std::size_t>(std::count(all.begin(), all.end(), '\n')) == r.errors.size());
}

TEST_CASE("more than one YAML document is an error") {
  const LoadResult r = load_config_string(kBase + "---\nleader: uav2\n");
  REQUIRE(r.errors.size() == 1);
  CHECK(r.errors[0].message.find("2 YAML documents") != std::string::npos);
}

TEST_CASE("a root that is not a map, and deep nesting, are errors") {
  for (const std::string& text : {std::string("- 1\n- 2\n"), std::string("just text\n"),
                                  std::string(100000, '[') + std::string(100000, ']')}) {
    const LoadResult r = load_config_string(text);
    CHECK_FALSE(r.ok());
    REQUIRE_FALSE(r.errors.empty());
    CHECK_FALSE(r.errors[0].message.empty());
  }
}

TEST_CASE("too many drones is an error naming the limit") {
  std::string drones = "drones:\n";
  for (std::size_t i = 0; i <= kMaxDrones; ++i)
    drones += "  - {name: d" + std::to_string(i) + ", ip: 127.0.1." + std::to_string(i + 1) + "}\n";
  const LoadResult r = load_config_string(drones + "leader: d0\n");
  REQUIRE(errors_at(r, "drones").size() == 1);
  CHECK(errors_at(r, "drones")[0].message.find("at most " + std::to_string(kMaxDrones)) !=
        std::string::npos);
}

TEST_CASE("damaged configs give errors, never an exception or a config with errors") {
  std::mt19937 rng(12345);
  const std::string alphabet = "{}[]:,-#&*!|>'\"%@` \n\t0.9e+az";
  int rejected = 0;
  for (int round = 0; round < 400; ++round) {
    std::string text = kBase;
    const int edits = 1 + static_cast<int>(rng() % 4);
    for (int k = 0; k < edits; ++k) {
      const std::size_t at = rng() % text.size();
      switch (rng() % 3) {
        case 0:
          text.erase(at, 1 + rng() % 8);
          break;
        case 1:
          text.insert(at, 1, alphabet[rng() % alphabet.size()]);
          break;
        default:
          text[at] = alphabet[rng() % alphabet.size()];
          break;
      }
    }
    LoadResult r;
    REQUIRE_NOTHROW(r = load_config_string(text));
    CHECK(r.ok() == r.errors.empty());
    for (const auto& e : r.errors) CHECK_FALSE(e.message.empty());
    rejected += r.ok() ? 0 : 1;
  }
  CHECK(rejected > 0);
}
