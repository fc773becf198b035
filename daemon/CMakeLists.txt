# dustdemd: the daemon / runner executable.  Verbs are dispatched from a table
# in main.c; `run` (run.c) runs one scene in the foreground, `inspect`
# (inspect.c) checks and summarises a checkpoint.
#
# dustdaemon is the part that other programs reuse (bench/checkpoint.c and
# tests/checkpoint link it): files, HDF5 checkpoints and snapshots.  HDF5 is
# a dependency of the daemon only; core/ and proto/ never see it.
add_library(dustdaemon STATIC
  files.c
  fault.c
  h5io.c
  checkpoint.c
  snapshot.c
  progress.c
)
target_include_directories(dustdaemon PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dustdaemon PUBLIC dustproto dustcore hdf5::hdf5 Threads::Threads)
# Provenance recorded in every checkpoint (informational, never checked).
target_compile_definitions(dustdaemon PRIVATE
  DUSTDEMD_BUILD_INFO="${CMAKE_C_COMPILER_ID} ${CMAKE_C_COMPILER_VERSION}, ${CMAKE_BUILD_TYPE}, HDF5 ${HDF5_VERSION}")

add_executable(dustdemd
  main.c
  run.c
  run_args.c
  inspect.c
)
target_link_libraries(dustdemd PRIVATE dustdaemon)

# `serve` (serve.c): the job server -- event loop, job table (jobs.c),
# workers (workers.c), disk writer (store.c), mailbox (events.c), log
# (log.c), CURVE keys and ZAP handler (curve.c).  Adds ZeroMQ and threads.
target_sources(dustdemd PRIVATE serve.c jobs.c workers.c store.c events.c log.c curve.c)
target_link_libraries(dustdemd PRIVATE PkgConfig::ZMQ Threads::Threads)
