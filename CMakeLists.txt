cmake_minimum_required(VERSION 3.22)
project(skein VERSION 0.1 LANGUAGES C CXX)

# ---- build options ---------------------------------------------------------
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
option(SKEIN_WERROR "Treat warnings as errors (CI)" OFF)
set(SKEIN_SANITIZE "" CACHE STRING "Sanitizer build: '', 'address' (ASan+UBSan) or 'thread' (TSan)")
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
# Fully static executables: the aarch64 cross build (cmake/aarch64-linux-gnu.cmake sets it), whose
# binaries must start on the target's older glibc (Ubuntu 18.04: 2.27). spdlog and fmt then build
# header-only (Debian ships them as .so only), yaml-cpp links its .a, and the control socket reads
# /etc/passwd and /etc/group itself instead of through NSS (daemon/account_files.hpp says why).
option(SKEIN_STATIC "Fully static executables (the cross build)" OFF)

add_compile_options(-Wall -Wextra)
# g++ 12 reports -Wdangling-pointer inside yaml-cpp 0.7's own headers (node/impl.h) after
# inlining, where system-header suppression does not reach. Not our code; off for GCC only.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  add_compile_options(-Wno-dangling-pointer)
  # ... and, at -O3 (Release), a -Wrestrict false positive inside std::string in loader.hpp.
  add_compile_options(-Wno-restrict)
endif()
if(SKEIN_WERROR)
  add_compile_options(-Werror)
endif()
if(NOT SKEIN_SANITIZE STREQUAL "" AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # Sanitizer instrumentation makes g++ 12 report maybe-uninitialized inside libstdc++'s
  # std::function (via Catch2), and -Wtsan for atomic_thread_fence: TSan models the seqlock's
  # fences conservatively (its tests still run race-free); neither is our code's warning.
  add_compile_options(-Wno-maybe-uninitialized)
  if(SKEIN_SANITIZE STREQUAL "thread")
    add_compile_options(-Wno-tsan)
  endif()
endif()
# Sanitizer builds compile at -O1 with line tables only (-g1) when the build type is the default:
# -O1 is the sanitizers' own advice, and their reports need file:line, not variables. Measured on
# tests/daemon/test_control_socket.cpp with ASan+UBSan: 58 s of CPU at -O2 -g, 25 s at -O1 -g1.
if(NOT SKEIN_SANITIZE STREQUAL "" AND CMAKE_BUILD_TYPE STREQUAL "RelWithDebInfo")
  set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O1 -g1 -DNDEBUG")
  set(CMAKE_C_FLAGS_RELWITHDEBINFO "-O1 -g1 -DNDEBUG")
endif()
if(SKEIN_SANITIZE STREQUAL "address")
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
elseif(SKEIN_SANITIZE STREQUAL "thread")
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
elseif(NOT SKEIN_SANITIZE STREQUAL "")
  message(FATAL_ERROR "SKEIN_SANITIZE must be '', 'address' or 'thread'")
endif()

# ---- dependencies: Debian 12 packages only, nothing vendored ----------------
find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)            # header-only Asio
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Catch2 2 REQUIRED)
include(Catch)
# Cyclone DDS (issue 15: ROS 2-compatible topics): built when found (Debian: cyclonedds-dev and
# cyclonedds-tools for idlc; tools/setup installs them). Without it skeind builds without the
# bridge and refuses a `dds:` config section. Not in the static cross build (no arm64 package).
if(NOT SKEIN_STATIC)
  find_package(CycloneDDS QUIET CONFIG)
endif()
set(SKEIN_WITH_DDS OFF)
if(CycloneDDS_FOUND)
  set(SKEIN_WITH_DDS ON)
  message(STATUS "Cyclone DDS ${CycloneDDS_VERSION}: the DDS bridge is built")
else()
  message(STATUS "Cyclone DDS not found: skeind is built without DDS")
endif()
if(SKEIN_STATIC)
  if(NOT SKEIN_SANITIZE STREQUAL "")
    message(FATAL_ERROR "SKEIN_STATIC and SKEIN_SANITIZE do not mix")
  endif()
  add_link_options(-static)
  # Debian's spdlog_header_only target links fmt::fmt (the .so): header-only fmt instead.
  set_target_properties(spdlog::spdlog_header_only PROPERTIES
    INTERFACE_LINK_LIBRARIES "Threads::Threads;fmt::fmt-header-only")
  set(SKEIN_SPDLOG spdlog::spdlog_header_only)
  set(SKEIN_FMT fmt::fmt-header-only)
  # Debian's yaml-cpp config exports only the .so; its .a sits beside it.
  find_library(SKEIN_YAML_CPP_A NAMES libyaml-cpp.a REQUIRED NO_DEFAULT_PATH
               HINTS ${yaml-cpp_DIR}/../..)
  get_target_property(yaml_inc yaml-cpp INTERFACE_INCLUDE_DIRECTORIES)
  add_library(skein_yaml_cpp_static STATIC IMPORTED)
  set_target_properties(skein_yaml_cpp_static PROPERTIES IMPORTED_LOCATION ${SKEIN_YAML_CPP_A}
                        INTERFACE_INCLUDE_DIRECTORIES "${yaml_inc}")
  set(SKEIN_YAML skein_yaml_cpp_static)
else()
  set(SKEIN_SPDLOG spdlog::spdlog)
  set(SKEIN_FMT fmt::fmt)
  set(SKEIN_YAML yaml-cpp)
endif()

# ---- libraries: one per part, sources globbed from src/<part>/ ---------------
# skein_library(<part> DEPS ...): builds src/<part>/*.cpp into skein_<part>.
function(skein_library part)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/${part}/*.cpp)
  if(srcs)
    add_library(skein_${part} STATIC ${srcs})
    target_include_directories(skein_${part} PUBLIC ${CMAKE_SOURCE_DIR}/include)
    target_link_libraries(skein_${part} PUBLIC ${ARG_DEPS})
  else()
    add_library(skein_${part} INTERFACE)
    target_include_directories(skein_${part} INTERFACE ${CMAKE_SOURCE_DIR}/include)
    target_link_libraries(skein_${part} INTERFACE ${ARG_DEPS})
  endif()
endfunction()

# Dependency order is the architecture: core is pure; the parts (mocap, tello) sit on core and rt
# and own their options as plain structs (mocap/options.hpp, tello/options.hpp, and the loop's
# daemon/loop_options.hpp, header only); config reads YAML and maps it onto those options
# (config.hpp aliases, config/to_parts.hpp), so config depends on the parts, never the reverse;
# sim and daemon, the shells, sit on top.
skein_library(core   DEPS Eigen3::Eigen)
skein_library(pidlab DEPS skein_core nlohmann_json::nlohmann_json)
skein_library(rt     DEPS Threads::Threads)
skein_library(mocap  DEPS skein_core skein_rt Boost::boost)
skein_library(tello  DEPS skein_core skein_rt Boost::boost)
skein_library(config DEPS skein_core skein_mocap skein_tello ${SKEIN_YAML})
skein_library(sim    DEPS skein_core skein_config skein_mocap skein_tello Boost::boost ${SKEIN_YAML}
                          nlohmann_json::nlohmann_json)
skein_library(daemon DEPS skein_core skein_rt skein_config skein_mocap skein_tello
                          ${SKEIN_SPDLOG} ${SKEIN_FMT} nlohmann_json::nlohmann_json Boost::boost)
if(SKEIN_STATIC)
  target_compile_definitions(skein_daemon PRIVATE SKEIN_LOCAL_ACCOUNTS=1)
endif()
skein_library(bench  DEPS skein_daemon skein_sim nlohmann_json::nlohmann_json)
if(SKEIN_WITH_DDS)
  # The ROS-compatible types (idl/skein_ros.idl) as C, generated by idlc at build time into
  # skein_dds_idl (its generated code compiled without our warning flags: not our code).
  idlc_generate(TARGET skein_dds_idl_gen FILES ${CMAKE_SOURCE_DIR}/idl/skein_ros.idl
                DEFAULT_EXTENSIBILITY final)
  add_library(skein_dds_idl STATIC)
  target_link_libraries(skein_dds_idl PRIVATE skein_dds_idl_gen)
  target_link_libraries(skein_dds_idl PUBLIC CycloneDDS::ddsc)
  target_include_directories(skein_dds_idl PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
  target_compile_options(skein_dds_idl PRIVATE -w)
  # The bridge (src/dds) sits on the daemon: skeind runs it beside the flight stack.
  skein_library(dds DEPS skein_daemon skein_dds_idl)
  target_compile_definitions(skein_config PUBLIC SKEIN_WITH_DDS=1)
  # skein-bench's remote section (src/bench/remote_run.cpp) flies two daemons with their bridges.
  target_link_libraries(skein_bench PUBLIC skein_dds)
endif()

# ---- executables: src/bin/<name>.cpp, thin mains over the parts --------------
function(skein_executable name)
  if(EXISTS ${CMAKE_SOURCE_DIR}/src/bin/${name}.cpp)
    add_executable(${name} ${CMAKE_SOURCE_DIR}/src/bin/${name}.cpp)
    target_link_libraries(${name} PRIVATE ${ARGN})
  endif()
endfunction()
skein_executable(skein-pidlab skein_pidlab CLI11::CLI11 nlohmann_json::nlohmann_json)
skein_executable(skein-sim    skein_sim CLI11::CLI11 ${SKEIN_SPDLOG} ${SKEIN_FMT})
if(SKEIN_WITH_DDS)
  skein_executable(skeind     skein_daemon skein_dds CLI11::CLI11)
else()
  skein_executable(skeind     skein_daemon CLI11::CLI11)
endif()
skein_executable(skeinctl     skein_daemon CLI11::CLI11)
skein_executable(skein-bench  skein_bench CLI11::CLI11)

# ---- tests -----------------------------------------------------------------
enable_testing()
set(SKEIN_SHARED_DIR ${CMAKE_SOURCE_DIR}/../shared CACHE PATH "The shared/ folder (captures)")
add_library(skein_catch_main STATIC ${CMAKE_SOURCE_DIR}/tests/catch_main.cpp)
target_link_libraries(skein_catch_main PUBLIC Catch2::Catch2)
target_compile_definitions(skein_catch_main PUBLIC
  SKEIN_SOURCE_DIR="${CMAKE_SOURCE_DIR}" SKEIN_SHARED_DIR="${SKEIN_SHARED_DIR}"
  SKEIN_BIN_DIR="${CMAKE_BINARY_DIR}/bin")

# Unit tests: tests/<part>/*.cpp -> one Catch2 binary per part, each TEST_CASE a ctest.
# ctest -j runs the entries side by side, beside the integration tests: a test case that binds
# binds its own address:port (its own 127.0.X.Y), and fixed test ports stay below 32768 (Linux's
# ephemeral range is 32768-60999: any auto-bound socket, of another test case or process, can
# take a port there first). Taken now: mocap 305xx-307xx, 30883-30887; daemon 31101-31105; tello
# 31889-31902; skein-bench's lab 21510/21511, 23883, 28889/28890, 29889/29900.
function(skein_unit_tests part)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/${part}/*.cpp)
  if(srcs)
    add_executable(test_${part} ${srcs})
    target_link_libraries(test_${part} PRIVATE skein_catch_main ${ARGN})
    # One label per test ("unit-<part>[-threaded]"): catch_discover_tests splits lists, and
    # ctest -L takes a regex, so -L threaded / -L unit select by substring.
    set(label unit-${part})
    if(part IN_LIST SKEIN_THREADED_PARTS)
      string(APPEND label -threaded)
    endif()
    # --warn NoTests: an entry whose name matches no test case FAILS instead of passing empty
    # (a ';' in a TEST_CASE name splits it into two entries that match nothing).
    catch_discover_tests(test_${part} TEST_PREFIX "${part}: " EXTRA_ARGS --warn NoTests
                         PROPERTIES LABELS ${label})
  endif()
endfunction()
# Parts whose tests run threads: the TSan build runs these (label "threaded").
set(SKEIN_THREADED_PARTS rt mocap tello sim daemon)
skein_unit_tests(core   skein_core)
skein_unit_tests(pidlab skein_pidlab)
skein_unit_tests(rt     skein_rt skein_mocap)
skein_unit_tests(mocap  skein_mocap skein_sim)
skein_unit_tests(tello  skein_tello)
skein_unit_tests(config skein_config)
skein_unit_tests(sim    skein_sim)
skein_unit_tests(daemon skein_daemon skein_sim)
if(SKEIN_SANITIZE STREQUAL "")  # the sanitizer builds leave out skein-bench and its parts (tools/test)
  skein_unit_tests(bench  skein_bench)
endif()
if(SKEIN_WITH_DDS)
  skein_unit_tests(dds  skein_dds)
endif()

# Integration tests: real processes on loopback; fixed ports, so never in parallel. Not in a
# cross build: they exec the binaries directly (tests/cross flies them through the emulator).
if(EXISTS ${CMAKE_SOURCE_DIR}/tests/integration/CMakeLists.txt AND NOT CMAKE_CROSSCOMPILING)
  add_subdirectory(tests/integration)
endif()
# tools/ checks over this build's binaries (label `tools`; not in a cross build: they exec them).
if(EXISTS ${CMAKE_SOURCE_DIR}/tests/tools/CMakeLists.txt AND NOT CMAKE_CROSSCOMPILING)
  add_subdirectory(tests/tools)
endif()
# The .deb under a real systemd (label `system`, tools/test's stage `system`).
# Plain builds only: the package is the plain build's (a sanitizer build's binaries would need the
# sanitizer runtimes in the tree, and the test is tools/test's system stage, once).
if(EXISTS ${CMAKE_SOURCE_DIR}/tests/system/CMakeLists.txt AND NOT CMAKE_CROSSCOMPILING
   AND SKEIN_SANITIZE STREQUAL "")
  add_subdirectory(tests/system)
endif()
# The cross build's own checks (label "cross"): the binaries' architecture and glibc needs, and
# one simulated flight of the cross-built binaries under the emulator.
if(CMAKE_CROSSCOMPILING)
  add_subdirectory(tests/cross)
endif()
if(EXISTS ${CMAKE_SOURCE_DIR}/tests/fuzz/CMakeLists.txt)
  add_subdirectory(tests/fuzz)
endif()
