# Benchmarks print figures; they are not tests (speed is never asserted).
add_executable(bench_throughput throughput.c)
target_link_libraries(bench_throughput PRIVATE dustcore)
add_executable(bench_cpe cpe.c)
target_link_libraries(bench_cpe PRIVATE dustcore)
