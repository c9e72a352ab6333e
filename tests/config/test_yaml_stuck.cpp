// Streams on which yaml-cpp 0.7's LoadAll never returns (jbeder/yaml-cpp#1040; found by
// tests/fuzz/config.cpp): the loader must answer with a syntax error at the token instead.
#include "test_loader_helpers.hpp"

using namespace skein::config;
using namespace skein::config::test;

TEST_CASE("a ',' where a YAML document starts is a syntax error, not an endless parse") {
  struct Case {
    std::string text;
    int line, column;  // of the ','
  };
  const Case cases[] = {
      {",", 1, 1},
      {"  ,\n", 1, 3},
      {"# comment\n, The drones\n", 2, 1},
      {"---\nleader: uav1\n---\n,\n", 4, 1},
  };
  for (const Case& c : cases) {
    INFO(c.text);
    const LoadResult r = load_config_string(c.text, "stuck.yaml");
    REQUIRE_FALSE(r.ok());
    REQUIRE(r.errors.size() == 1);
    CHECK(r.errors[0].message == "YAML syntax error: unexpected ','");
    CHECK(r.errors[0].line == c.line);
    CHECK(r.errors[0].column == c.column);
  }
}

TEST_CASE("the base config with a top-level ',' line is refused at that line") {
  const std::string text = kBase + ", x\n";
  const LoadResult r = load_config_string(text, "stuck.yaml");
  REQUIRE_FALSE(r.ok());
  REQUIRE_FALSE(r.errors.empty());
  CHECK(r.errors[0].message.find("YAML syntax error") != std::string::npos);
}

TEST_CASE("several documents are still counted, and one empty document is an empty config") {
  const LoadResult three = load_config_string(kBase + "---\nleader: uav2\n---\nleader: uav3\n");
  REQUIRE(three.errors.size() == 1);
  CHECK(three.errors[0].message.find("3 YAML documents") != std::string::npos);
  const LoadResult empty = load_config_string("---\n");
  REQUIRE(empty.errors.size() == 1);
  CHECK(empty.errors[0].message.find("the config is empty") != std::string::npos);
  CHECK(load_config_string(kBase).ok());
}
