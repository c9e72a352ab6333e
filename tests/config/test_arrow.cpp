// The dependency arrow: config depends on the parts, never the reverse. config.hpp pulls no
// yaml-cpp (loader.hpp is the reader), and no mocap/tello/loop-options file or CMake target
// names config.
#include "skein/config/config.hpp"  // first and alone: what it pulls in is checked below

#ifdef YAML_CPP_API
#error "skein/config/config.hpp includes yaml-cpp: the raw YAML belongs to loader.hpp"
#endif

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace {
std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}
}  // namespace

TEST_CASE("arrow: mocap, tello and the loop options include nothing of config") {
  namespace fs = std::filesystem;
  const fs::path root = SKEIN_SOURCE_DIR;
  int files = 0;
  for (const char* dir : {"include/skein/mocap", "include/skein/tello", "src/mocap", "src/tello"})
    for (const auto& e : fs::directory_iterator(root / dir)) {
      ++files;
      INFO(e.path().string());
      CHECK(slurp(e.path()).find("skein/config/") == std::string::npos);
    }
  CHECK(files >= 10);
  CHECK(slurp(root / "include/skein/daemon/loop_options.hpp").find("#include \"") ==
        std::string::npos);
}

TEST_CASE("arrow: skein_mocap and skein_tello do not link skein_config") {
  const std::string cmake = slurp(std::filesystem::path(SKEIN_SOURCE_DIR) / "CMakeLists.txt");
  for (const std::string part : {"mocap", "tello"}) {
    const auto at = cmake.find("skein_library(" + part);
    REQUIRE(at != std::string::npos);
    const std::string line = cmake.substr(at, cmake.find('\n', at) - at);
    INFO(line);
    CHECK(line.find("skein_config") == std::string::npos);
  }
}
