# Cross-compiling for aarch64 (a Jetson) with Debian's cross toolchain (crossbuild-essential-arm64);
# tools/cross aarch64 installs it and uses this file. The result is fully static (SKEIN_STATIC):
# it starts on any aarch64 Linux, Ubuntu 18.04's glibc 2.27 included, because it needs no glibc
# of the target's at all. Tests run through qemu-aarch64 (qemu-user): a static binary needs no
# -L sysroot.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
# Multiarch: the arm64 -dev packages' CMake configs and libraries are in /usr/lib/aarch64-linux-gnu
# (searched through CMAKE_LIBRARY_ARCHITECTURE); the header-only ones are shared with amd64.
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)
set(CMAKE_CROSSCOMPILING_EMULATOR qemu-aarch64)
set(SKEIN_STATIC ON CACHE BOOL "Fully static executables" FORCE)
# -O2 without debug info: the cross build is for shipping and for a test stage whose CI time
# counts (debug info roughly doubles the compile and link time).
set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "")
set(CMAKE_C_FLAGS_RELWITHDEBINFO "-O2 -g0 -DNDEBUG" CACHE STRING "")
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O2 -g0 -DNDEBUG" CACHE STRING "")
