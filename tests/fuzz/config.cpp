// Fuzz target: the config loader (config/loader.hpp load_config_string) on any text.
// Properties: never throws; a config is returned if and only if there are no errors; every
// error has a non-empty message and a position inside the text (line/column 0 or 1-based, the
// line at most the text's line count + 1); format_errors() gives one line per error; a
// config that loads has the drones and formations the limits allow.
#include <cstddef>
#include <cstdint>
#include <string>

#include "skein/config/loader.hpp"
#include "tests/fuzz/check.hpp"

namespace cfg = skein::config;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const cfg::LoadResult r = cfg::load_config_string(text, "fuzz.yaml");
  FUZZ_CHECK(r.ok() == r.errors.empty());
  if (!r.ok()) {
    std::size_t lines = 1;
    for (char c : text) lines += c == '\n';
    for (const cfg::ConfigError& e : r.errors) {
      FUZZ_CHECK(!e.message.empty());
      FUZZ_CHECK(e.file == "fuzz.yaml");
      FUZZ_CHECK(e.line >= 0 && e.column >= 0);
      FUZZ_CHECK(static_cast<std::size_t>(e.line) <= lines + 1);
    }
    const std::string all = cfg::format_errors(r.errors);
    std::size_t newlines = 0;
    for (char c : all) newlines += c == '\n';
    FUZZ_CHECK(newlines >= r.errors.size());
    return 0;
  }
  FUZZ_CHECK(r.config->drones.size() <= cfg::kMaxDrones);
  FUZZ_CHECK(r.config->formations.size() <= cfg::kMaxFormations);
  return 0;
}
