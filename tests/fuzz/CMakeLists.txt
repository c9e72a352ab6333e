# libFuzzer targets for every parser of untrusted input (tools/fuzz runs them).
# Built only with -DSKEIN_FUZZ=ON and Clang; otherwise this folder adds nothing.
# Each target is also a ctest ("fuzz: <target>") that runs its seed corpus and its regression
# inputs once (-runs=0), so a crash found by fuzzing stays fixed.
option(SKEIN_FUZZ "Build the libFuzzer targets in tests/fuzz (Clang only)" OFF)
if(NOT SKEIN_FUZZ)
  return()
endif()
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(WARNING "SKEIN_FUZZ needs Clang (CXX=clang++); no fuzz targets are built")
  return()
endif()

# Coverage instrumentation for the parsers' libraries; the harnesses link libFuzzer itself.
# ASan+UBSan come from SKEIN_SANITIZE=address (tools/fuzz sets it).
foreach(lib skein_core skein_mocap skein_tello skein_config skein_sim skein_daemon)
  get_target_property(kind ${lib} TYPE)
  if(NOT kind STREQUAL "INTERFACE_LIBRARY")
    target_compile_options(${lib} PRIVATE -fsanitize=fuzzer-no-link)
  endif()
endforeach()

# skein_fuzz_target(<name> <libs...>): tests/fuzz/<name>.cpp -> executable fuzz_<name> in <build>/bin.
function(skein_fuzz_target name)
  add_executable(fuzz_${name} ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cpp)
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_${name} PRIVATE ${ARGN})
  target_include_directories(fuzz_${name} PRIVATE ${CMAKE_SOURCE_DIR})
  # -runs=0 over directories: every file in them is executed once, nothing is written back.
  add_test(NAME "fuzz: ${name}"
           COMMAND fuzz_${name} -runs=0 ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}
                   ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
  set_tests_properties("fuzz: ${name}" PROPERTIES LABELS fuzz)
  set_property(GLOBAL APPEND PROPERTY SKEIN_FUZZ_TARGETS fuzz_${name})
endfunction()

skein_fuzz_target(natnet skein_mocap)
skein_fuzz_target(vrpn skein_mocap)
skein_fuzz_target(tello_state skein_tello)
skein_fuzz_target(tello_reply skein_tello)
skein_fuzz_target(control_request skein_daemon)
skein_fuzz_target(config skein_config)
skein_fuzz_target(roundtrip skein_sim skein_mocap)

# `cmake --build <dir> --target fuzz` builds every harness.
get_property(all GLOBAL PROPERTY SKEIN_FUZZ_TARGETS)
add_custom_target(fuzz DEPENDS ${all})

# The seed writer (run by hand; its output is committed in corpus/).
add_executable(fuzz_make_seeds ${CMAKE_CURRENT_SOURCE_DIR}/make_seeds.cpp)
target_link_libraries(fuzz_make_seeds PRIVATE skein_sim skein_mocap)
target_include_directories(fuzz_make_seeds PRIVATE ${CMAKE_SOURCE_DIR})
