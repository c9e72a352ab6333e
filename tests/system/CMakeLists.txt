# The system test: the amd64 .deb (tools/package) installed into a throwaway Debian 12 tree, then
# that tree booted with systemd as PID 1 (systemd-nspawn, a private network: its own loopback, so
# no lab port of the host's and no RESOURCE_LOCK) and skeind.service flown under it against
# skein-sim. Label `system` (tools/test's stage of that name runs it; the plain stage leaves it
# out). Needs root, debootstrap and systemd-container; exit 77 = skipped (the container cannot
# start), with the reason printed. The Debian tree is built once per build dir (BUILD/system/base).
if(TARGET skeind AND TARGET skeinctl AND TARGET skein-sim)
  set(name "system: the amd64 package installs and skeind.service flies under systemd in a container")
  add_test(NAME "${name}"
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/package_systemd.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR})
  set_tests_properties("${name}" PROPERTIES LABELS system TIMEOUT 900 SKIP_RETURN_CODE 77
                       RUN_SERIAL TRUE)
endif()
