# tests/fuzz -- the protocol decoder under fuzzing.
# fuzz_messages.c is a libFuzzer target.  Always built with replay.c's main
# as fuzz_messages_replay, which runs the committed corpus (corpus/: seeds
# and every crash input found) once, as a normal test.  With clang and
# -DDUST_FUZZ=ON also the libFuzzer binary fuzz_messages, which
# deploy/test.sh runs for a bounded time.
add_executable(fuzz_messages_replay fuzz_messages.c replay.c)
target_link_libraries(fuzz_messages_replay PRIVATE dustproto)
add_test(NAME fuzz_messages_replay COMMAND fuzz_messages_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
set_tests_properties(fuzz_messages_replay PROPERTIES LABELS "fast;fuzz;proto" TIMEOUT 60)

if(DUST_FUZZ)
  add_executable(fuzz_messages fuzz_messages.c)
  target_compile_options(fuzz_messages PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_messages PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_messages PRIVATE dustproto)
endif()
