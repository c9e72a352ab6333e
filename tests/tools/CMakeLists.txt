# The tools' own checks that need this build's binaries but fly nothing (label `tools`): no
# socket is bound, so no RESOURCE_LOCK. tools/demo's config for 300 drones, its drones taken from
# skein-sim --print-drones, accepted by skeind --check-config (tests/tools/demo_config.py).
if(TARGET skein-sim AND TARGET skeind)
  set(name "tools: tools/demo writes a 300-drone config with skein-sim's addresses, skeind accepts it")
  add_test(NAME "${name}"
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/demo_config.py ${CMAKE_SOURCE_DIR}
                   ${CMAKE_BINARY_DIR}/bin)
  set_tests_properties("${name}" PROPERTIES LABELS tools TIMEOUT 300)
endif()
