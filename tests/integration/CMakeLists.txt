# Integration tests: real skein-sim / skeind / skeinctl processes on loopback. They bind fixed
# ports (8890, 1510, 3883, 127.0.0.N:8889), so they share one RESOURCE_LOCK and never run at
# the same time under ctest -j. Each TEST_CASE is its own ctest entry.
file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(srcs)
  add_executable(test_integration ${srcs})
  target_link_libraries(test_integration PRIVATE skein_catch_main skein_config skein_tello
                        skein_mocap nlohmann_json::nlohmann_json Threads::Threads)
  # skein-bench only in a plain build: tools/test runs the bench smoke test there alone (under a
  # sanitizer it would measure the sanitizer), and the sanitizer builds skip building it.
  set(itest_deps skeind skeinctl skein-sim)
  if(SKEIN_SANITIZE STREQUAL "")
    list(APPEND itest_deps skein-bench)
  endif()
  foreach(t ${itest_deps})
    if(TARGET ${t})
      add_dependencies(test_integration ${t})
    endif()
  endforeach()
  catch_discover_tests(test_integration TEST_PREFIX "integration: " EXTRA_ARGS --warn NoTests
    PROPERTIES LABELS integration-threaded RESOURCE_LOCK skein_lab TIMEOUT 300)
endif()

# A Tello client that binds 0.0.0.0:8889 (DJITelloPy's way) against skein-sim in two network
# namespaces (tools/netns-lab, the README's recipe). Needs root; SKEIN_NO_NETNS=1 skips it.
if(TARGET skein-sim)
  add_test(NAME "integration: a client bound to 0.0.0.0:8889 flies the sim across network namespaces"
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/netns_client.sh $<TARGET_FILE:skein-sim>)
  set_tests_properties("integration: a client bound to 0.0.0.0:8889 flies the sim across network namespaces"
    PROPERTIES LABELS integration RESOURCE_LOCK skein_lab TIMEOUT 120 SKIP_RETURN_CODE 77)
endif()

# The DDS flights (issue 15): their own binary, built with the generated ROS-compatible types
# when skeind is built with Cyclone DDS. Label integration-dds: not "threaded", so the TSan build
# leaves them out (Cyclone's libddsc is not TSan-instrumented).
if(TARGET skein_dds_idl AND TARGET skeind)
  add_executable(test_dds_integration ${CMAKE_CURRENT_SOURCE_DIR}/dds/test_dds_flight.cpp
                 ${CMAKE_CURRENT_SOURCE_DIR}/dds/test_two_daemons.cpp)
  target_link_libraries(test_dds_integration PRIVATE skein_catch_main skein_config skein_dds_idl
                        nlohmann_json::nlohmann_json Threads::Threads)
  add_dependencies(test_dds_integration skeind skeinctl skein-sim)
  # SKIP_RETURN_CODE 77: a case that cannot run here says why and exits 77 (the DDS traffic cut
  # without root or iptables), and ctest reports it skipped, not passed.
  catch_discover_tests(test_dds_integration TEST_PREFIX "integration: " EXTRA_ARGS --warn NoTests
    PROPERTIES LABELS integration-dds RESOURCE_LOCK skein_lab TIMEOUT 300 SKIP_RETURN_CODE 77)
endif()
