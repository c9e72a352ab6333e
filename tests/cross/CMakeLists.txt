# The cross build's checks (label "cross"); ctest runs them on the build host. The unit tests
# themselves run through CMAKE_CROSSCOMPILING_EMULATOR (the toolchain file) like in any build.
set(cross_bins $<TARGET_FILE:skeind> $<TARGET_FILE:skeinctl> $<TARGET_FILE:skein-sim>)
set(static_flag "")
if(SKEIN_STATIC)
  set(static_flag --static)
endif()
# Ubuntu 18.04 (Jetson Nano) has glibc 2.27: the oldest target.
add_test(NAME "cross: skeind, skeinctl, skein-sim are ${CMAKE_SYSTEM_PROCESSOR} ELF needing glibc <= 2.27"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_elf.sh AArch64 2.27 ${static_flag} ${cross_bins})
# The check itself fails where it should: a host binary (wrong machine), and the cross
# toolchain's own libstdc++ (AArch64, but needs Debian 12's glibc 2.36).
add_test(NAME "cross: the ELF check refuses a host binary"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_elf.sh AArch64 2.27 /bin/sh)
add_test(NAME "cross: the ELF check refuses a library needing a newer glibc"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_elf.sh AArch64 2.27
                 /usr/${CMAKE_LIBRARY_ARCHITECTURE}/lib/libstdc++.so.6)
set_tests_properties("cross: the ELF check refuses a host binary" PROPERTIES
  PASS_REGULAR_EXPRESSION "FAIL: machine is 'Advanced Micro Devices X86-64', not AArch64")
set_tests_properties("cross: the ELF check refuses a library needing a newer glibc" PROPERTIES
  PASS_REGULAR_EXPRESSION "FAIL: needs GLIBC_2\\.3[0-9] > 2\\.27")
# One simulated flight of the cross-built skein-sim, skeind and skeinctl under the emulator, on
# loopback (the integration tests' lab ports: their resource lock).
add_test(NAME "cross: integration: a flight of the ${CMAKE_SYSTEM_PROCESSOR} binaries under the emulator"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/flight.py ${CMAKE_CROSSCOMPILING_EMULATOR}
                 ${CMAKE_BINARY_DIR}/bin ${CMAKE_SOURCE_DIR}/config/sim.yaml)
set_tests_properties(
  "cross: skeind, skeinctl, skein-sim are ${CMAKE_SYSTEM_PROCESSOR} ELF needing glibc <= 2.27"
  "cross: the ELF check refuses a host binary"
  "cross: the ELF check refuses a library needing a newer glibc"
  PROPERTIES LABELS cross)
set_tests_properties(
  "cross: integration: a flight of the ${CMAKE_SYSTEM_PROCESSOR} binaries under the emulator"
  PROPERTIES LABELS cross-integration RESOURCE_LOCK skein_lab TIMEOUT 600)
