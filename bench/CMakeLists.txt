# Benchmarks print figures; they are not tests (speed is never asserted).
add_executable(bench_throughput throughput.c)
target_link_libraries(bench_throughput PRIVATE dustcore)
add_executable(bench_cpe cpe.c)
target_link_libraries(bench_cpe PRIVATE dustcore)
# Accuracy against cost (bench/accuracy.sh runs it; docs/accuracy.md).  It
# reuses the cluster set-ups of the conservation test.
add_executable(bench_accuracy accuracy/main.c accuracy/plan.c accuracy/runs.c accuracy/raw.c accuracy/stats.c
                              accuracy/table.c)
target_include_directories(bench_accuracy PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/accuracy ${PROJECT_SOURCE_DIR}/support)
target_link_libraries(bench_accuracy PRIVATE dustcore m)
# Per-step cost of each contact effect (docs/performance.md).
add_executable(bench_effect_cost effect_cost.c)
target_link_libraries(bench_effect_cost PRIVATE dustcore m)
# The device engine against the CPU engine (docs/gpu.md; deploy/gpu-check.sh).
add_executable(bench_gpu gpu.c)
target_link_libraries(bench_gpu PRIVATE dustcore m)
# Checkpoint write/read time, file size and overhead (docs/checkpoint.md);
# links the daemon's checkpoint writer (and so HDF5).
if(NOT DUST_CORE_ONLY)
  add_executable(bench_checkpoint checkpoint.c)
  target_link_libraries(bench_checkpoint PRIVATE duststate)
endif()
# The stopping rule against full-length runs (bench/stopping.sh; docs/stopping.md).
add_executable(bench_stopping stopping.c)
target_link_libraries(bench_stopping PRIVATE dustcore m)
# Peak arithmetic and memory bandwidth of the cores, for the roofline of
# docs/performance.md (x86-64 vectors through target attributes, no -march).
add_executable(bench_roofline roofline.c)
target_link_libraries(bench_roofline PRIVATE Threads::Threads)
# The threshold search on a synthetic probit of known x_c (docs/search.md):
# pure library, no DEM.
add_executable(bench_search_synthetic search_synthetic.c)
target_link_libraries(bench_search_synthetic PRIVATE dustsearch m)
# The cost of DIR/diagnostics.csv at the default cadence, as a share of the
# time step (docs/diagnostics.md, "Cost"); links the daemon's diagnostics writer.
if(NOT DUST_CORE_ONLY)
  add_executable(bench_diagnostics_cost diagnostics_cost.c)
  target_link_libraries(bench_diagnostics_cost PRIVATE duststate m)
endif()
