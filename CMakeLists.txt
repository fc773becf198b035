# dustdem -- DEM of dust-aggregate collisions (Wada et al. 2007 contact model).
cmake_minimum_required(VERSION 3.18)
project(dustdem VERSION 0.1.0 LANGUAGES C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
# Release: -O3 (the default -O3 of CMake is kept); no -ffast-math, no -march:
# results must be bitwise reproducible across machines of one architecture.
set(CMAKE_C_FLAGS_RELEASE "-O3 -DNDEBUG")
set(CMAKE_C_FLAGS_RELWITHDEBINFO "-O2 -g")

option(DUST_WERROR "Treat warnings as errors (CI turns this on)" OFF)
option(DUST_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(DUST_LONG_TESTS "Register tests labelled 'long' as well" ON)
option(DUST_FUZZ "Build the libFuzzer target of the protocol decoder (clang only, tests/fuzz)" OFF)

add_compile_options(-Wall -Wextra -Wshadow -Wpointer-arith -Wstrict-prototypes -Wmissing-prototypes
                    -Wvla -Wformat=2 -ffp-contract=off)
if(CMAKE_C_COMPILER_ID MATCHES "Clang")
  # a vectorisation hint (core/sim_kernels.c VEC_LOOP) that an -O1 build does not honour is no defect
  add_compile_options(-Wno-pass-failed)
endif()
if(DUST_WERROR)
  add_compile_options(-Werror)
endif()
if(DUST_SANITIZE)
  add_compile_options(-O1 -g -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(DUST_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "DUST_FUZZ needs clang (libFuzzer): CC=clang cmake -DDUST_FUZZ=ON ...")
  endif()
  # Coverage feedback and sanitizers in every library the fuzz target links.
  add_compile_options(-g -O1 -fno-omit-frame-pointer -fsanitize=fuzzer-no-link,address,undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# OpenMP: only tests that run several simulations at once (the engine has its own threads).
find_package(OpenMP REQUIRED COMPONENTS C)
find_package(cJSON REQUIRED)
# HDF5 (Debian libhdf5-dev 1.10.8, serial) for checkpoints: linked by daemon/ only.
find_package(HDF5 REQUIRED COMPONENTS C)
# ZeroMQ (Debian libzmq3-dev 4.3.4; pkg-config only, no CMake config) for the
# job server and the client; threads for the server's workers.
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZMQ REQUIRED IMPORTED_TARGET libzmq)
find_package(Threads REQUIRED)

add_subdirectory(core)
add_subdirectory(proto)
add_subdirectory(report)
add_subdirectory(daemon)
add_subdirectory(client)
add_subdirectory(bench)

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
