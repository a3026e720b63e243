# Cross build for armhf boards (Debian's arm-linux-gnueabihf cross compiler: apt-get install g++-arm-linux-gnueabihf; or
# scripts/install-deps --cross). docs/embedded.md:
#   cmake -S . -B build/armhf -G Ninja --toolchain cmake/toolchain-armhf.cmake -DACCELID_CORE_ONLY=ON
# Executables run on this machine through qemu-user (ctest and try_run use CMAKE_CROSSCOMPILING_EMULATOR).
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR arm)
set(CMAKE_C_COMPILER arm-linux-gnueabihf-gcc)
set(CMAKE_CXX_COMPILER arm-linux-gnueabihf-g++)
# No contraction of a * b + c into fused multiply-adds (GCC's default where the target has them, as aarch64
# does; x86-64's baseline does not): the board then computes what the build machine computes, to ~1e-15
# (scripts/cross-test). Remove it for FMA's speed; the estimators then differ from x86-64 by up to ~1e-12.
set(CMAKE_CXX_FLAGS_INIT "-ffp-contract=off")
set(CMAKE_LIBRARY_ARCHITECTURE arm-linux-gnueabihf)
# The target's libraries come from Debian's cross packages (/usr/arm-linux-gnueabihf); the header-only dependencies
# (Eigen, Boost, fast_float) are the build machine's, which Debian's cross compilers search in /usr/include.
set(CMAKE_FIND_ROOT_PATH /usr/arm-linux-gnueabihf)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)
find_program(ACCELID_QEMU qemu-arm)
if(ACCELID_QEMU)
  set(CMAKE_CROSSCOMPILING_EMULATOR ${ACCELID_QEMU} -L /usr/arm-linux-gnueabihf)
endif()
