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
  aggregate.c
  aggregate_cpe.c
  aggregate_bpca.c
  aggregate_bcca.c
  aggregate_file.c
  collision.c
  scene.c
  analysis.c
  outcome.c
  job.c
)
target_include_directories(dustcore PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dustcore PUBLIC OpenMP::OpenMP_C m)
