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

add_compile_options("$<$<COMPILE_LANGUAGE:C>:-Wall;-Wextra;-Wshadow;-Wpointer-arith;-Wstrict-prototypes>"
                    "$<$<COMPILE_LANGUAGE:C>:-Wmissing-prototypes;-Wvla;-Wformat=2;-ffp-contract=off>")
if(CMAKE_C_COMPILER_ID MATCHES "Clang")
  # a vectorisation hint (core/engine/contact_pass.c VEC_LOOP) that an -O1 build does not honour is no defect
  add_compile_options("$<$<COMPILE_LANGUAGE:C>:-Wno-pass-failed>")
endif()
if(DUST_WERROR)
  add_compile_options("$<$<COMPILE_LANGUAGE:C>:-Werror>")
endif()
if(DUST_SANITIZE)
  add_compile_options("$<$<COMPILE_LANGUAGE:C>:-O1;-g;-fno-omit-frame-pointer;-fsanitize=address,undefined>"
                      "$<$<COMPILE_LANGUAGE:C>:-fno-sanitize-recover=undefined>")
  add_link_options(-fsanitize=address,undefined)
endif()

# The CUDA engine (core/gpu/engine_cuda.cu).  OFF: not built (the default;
# the device algorithms are still built and tested through the host backend).
# AUTO: built when nvcc is found (also in /usr/local/cuda/bin).  ON: required.
set(DUST_CUDA "OFF" CACHE STRING "Build the CUDA engine: OFF, AUTO or ON")
set_property(CACHE DUST_CUDA PROPERTY STRINGS OFF AUTO ON)
set(DUST_HAVE_CUDA OFF)
if(NOT DUST_CUDA STREQUAL "OFF")
  if(NOT CMAKE_CUDA_COMPILER AND NOT DEFINED ENV{CUDACXX} AND EXISTS /usr/local/cuda/bin/nvcc)
    set(CMAKE_CUDA_COMPILER /usr/local/cuda/bin/nvcc)
  endif()
  include(CheckLanguage)
  check_language(CUDA)
  if(CMAKE_CUDA_COMPILER)
    if(NOT DEFINED CMAKE_CUDA_ARCHITECTURES)
      set(CMAKE_CUDA_ARCHITECTURES 90) # H100 / H200
    endif()
    enable_language(CUDA)
    find_package(CUDAToolkit REQUIRED)
    set(DUST_HAVE_CUDA ON)
    message(STATUS "dustdem: CUDA engine enabled (${CMAKE_CUDA_COMPILER}, sm_${CMAKE_CUDA_ARCHITECTURES})")
  elseif(DUST_CUDA STREQUAL "ON")
    message(FATAL_ERROR "DUST_CUDA=ON but no CUDA compiler was found (set CMAKE_CUDA_COMPILER or CUDACXX)")
  else()
    message(STATUS "dustdem: no CUDA compiler found, building without the CUDA engine")
  endif()
endif()
if(DUST_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "DUST_FUZZ needs clang (libFuzzer): CC=clang cmake -DDUST_FUZZ=ON ...")
  endif()
  # Coverage feedback and sanitizers in every library the fuzz target links.
  add_compile_options(-g -O1 -fno-omit-frame-pointer -fsanitize=fuzzer-no-link,address,undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# DUST_CORE_ONLY: only core/ (with the CUDA engine when DUST_CUDA finds nvcc),
# the tests and benchmarks that need nothing else.  For a machine without
# cJSON, HDF5 and ZeroMQ, such as the GPU machine of deploy/gpu-check.sh.
option(DUST_CORE_ONLY "Build only core/, its tests and benchmarks (no cJSON, HDF5, ZeroMQ)" OFF)

# OpenMP: only tests that run several simulations at once (the engine has its own threads).
find_package(OpenMP REQUIRED COMPONENTS C)
# Threads: the engine's own team (core/engine/pool.c) and the server's workers.
find_package(Threads REQUIRED)
if(NOT DUST_CORE_ONLY)
  find_package(cJSON REQUIRED)
  # HDF5 (Debian libhdf5-dev 1.10.8, serial) for checkpoints: linked by daemon/ only.
  find_package(HDF5 REQUIRED COMPONENTS C)
  # ZeroMQ (Debian libzmq3-dev 4.3.4; pkg-config only, no CMake config) for the
  # job server and the client; threads for the server's workers.
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(ZMQ REQUIRED IMPORTED_TARGET libzmq)
endif()

add_subdirectory(core)
# libdustsearch: the threshold search (libc + libm only), docs/search.md
add_subdirectory(search)
if(NOT DUST_CORE_ONLY)
  add_subdirectory(cli)
  add_subdirectory(proto)
  add_subdirectory(report)
  add_subdirectory(daemon)
  add_subdirectory(client)
endif()
add_subdirectory(bench)

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
