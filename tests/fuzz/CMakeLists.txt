# tests/fuzz -- the protocol decoder and the file readers under fuzzing.
# Each target is a libFuzzer entry point (LLVMFuzzerTestOneInput):
#   fuzz_messages  the protocol decoder (proto/messages.c), corpus/
#   fuzz_hdf5      the checkpoint, snapshot and particle-set readers of
#                  HDF5 files, fed from memory (daemon/state), corpus-hdf5/
#   fuzz_csv       the CSV particle reader (proto/particles_csv.c),
#                  corpus-csv/
# Always built with replay.c's main as <target>_replay, which runs the
# committed corpus (seeds and every crash input found) once, as a normal
# test.  With clang and -DDUST_FUZZ=ON also the libFuzzer binaries, which
# deploy/test.sh runs for a bounded time.
function(dust_fuzz_target t corpus lib labels)
  add_executable(${t}_replay ${t}.c replay.c)
  target_link_libraries(${t}_replay PRIVATE ${lib})
  add_test(NAME ${t}_replay COMMAND ${t}_replay ${CMAKE_CURRENT_SOURCE_DIR}/${corpus})
  set_tests_properties(${t}_replay PROPERTIES LABELS "${labels}" TIMEOUT 120)
  if(DUST_FUZZ)
    add_executable(${t} ${t}.c)
    target_compile_options(${t} PRIVATE -fsanitize=fuzzer)
    target_link_options(${t} PRIVATE -fsanitize=fuzzer)
    target_link_libraries(${t} PRIVATE ${lib})
  endif()
endfunction()
dust_fuzz_target(fuzz_messages corpus dustproto "fast;fuzz;proto")
dust_fuzz_target(fuzz_hdf5 corpus-hdf5 duststate "fast;fuzz;checkpoint")
dust_fuzz_target(fuzz_csv corpus-csv dustproto "fast;fuzz;proto")
# HDF5's own leak on a corrupt-file error path (tests/checkpoint/lsan.supp)
set_property(TEST fuzz_hdf5_replay APPEND PROPERTY ENVIRONMENT
             "LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/checkpoint/lsan.supp")
