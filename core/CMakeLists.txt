# libdustcore: the engine.  Depends on libc (with POSIX threads) and libm only;
# its threads are its own team (pool.c), not OpenMP.
add_library(dustcore STATIC
  errors.c
  system.c
  rng.c
  fragments.c
  hash.c
  effects/material.c
  effects/registry.c
  engine/pool.c
  engine/mem.c
  engine/nlist.c
  engine/sim.c
  engine/isa.c
  engine/state.c
  engine/diagnostics.c
  engine/gpu/gpu.c
  engine/gpu/engine_host.c
  aggregates/registry.c
  aggregates/cpe.c
  aggregates/bpca.c
  aggregates/bcca.c
  aggregates/file.c
  aggregates/relax.c
  aggregates/compressed.c
  job/collision.c
  job/scene.c
  job/outcome.c
  job/job.c
)
target_include_directories(dustcore PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dustcore PUBLIC Threads::Threads m)
# sqrt needs no errno check: lets the compiler vectorise it (values unchanged).
target_compile_options(dustcore PRIVATE -fno-math-errno)
# The kernels also assume no floating-point traps (none are ever enabled):
# the compiler may then evaluate both sides of a selection in vector lanes.
# Neither option changes a computed value (engine/isa.h: all levels agree).

# The contact pass, compiled once per instruction-set level (engine/isa.h): the
# baseline everywhere; AVX2 and AVX-512 on x86-64, chosen at run time from
# the CPU.  All levels give the same bits.
function(dust_kernels isa)
  add_library(dustkernels_${isa} OBJECT engine/contact_pass.c)
  target_include_directories(dustkernels_${isa} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(dustkernels_${isa} PRIVATE KERNELS_ISA=${isa} ${ARGN})
  target_compile_options(dustkernels_${isa} PRIVATE -fno-math-errno -fno-trapping-math ${DUST_KERNELS_FLAGS_${isa}})
  target_sources(dustcore PRIVATE $<TARGET_OBJECTS:dustkernels_${isa}>)
endfunction()
dust_kernels(baseline KERNELS_ALL)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  set(DUST_KERNELS_FLAGS_avx2 -march=x86-64-v3)
  set(DUST_KERNELS_FLAGS_avx512 -march=x86-64-v4 -mprefer-vector-width=512)
  dust_kernels(avx2)
  dust_kernels(avx512)
  target_compile_definitions(dustcore PRIVATE DUST_KERNELS_X86)
endif()

# The CUDA backend of the device engine (see the top-level DUST_CUDA).
if(DUST_HAVE_CUDA)
  add_library(dustcuda STATIC engine/gpu/engine_cuda.cu)
  target_include_directories(dustcuda PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  # -fmad=false: no fused multiply-add, as -ffp-contract=off on the CPU.
  target_compile_options(dustcuda PRIVATE -fmad=false -Xcompiler=-Wall,-Wextra)
  if(DUST_WERROR)
    target_compile_options(dustcuda PRIVATE -Werror=all-warnings -Xcompiler=-Werror)
  endif()
  set_target_properties(dustcuda PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_link_libraries(dustcuda PUBLIC CUDA::cudart_static)
  target_compile_definitions(dustcore PRIVATE DUST_HAVE_CUDA=1)
  target_link_libraries(dustcore PUBLIC dustcuda)
endif()
