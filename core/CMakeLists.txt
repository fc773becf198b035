# libdustcore: the engine.  Depends on libc, libm and OpenMP only.
add_library(dustcore STATIC
  errors.c
  material.c
  system.c
  effects/registry.c
  nlist.c
  sim.c
  sim_kernels.c
  state.c
  rng.c
  aggregate_cpe.c
  collision.c
  scene.c
  analysis.c
  outcome.c
  job.c
  gpu/gpu.c
  gpu/engine_host.c
)
target_include_directories(dustcore PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dustcore PUBLIC OpenMP::OpenMP_C m)

# The CUDA backend of the device engine (see the top-level DUST_CUDA).
if(DUST_HAVE_CUDA)
  add_library(dustcuda STATIC gpu/engine_cuda.cu)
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
