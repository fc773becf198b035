# Tests in layers, named for what they prove.  Labels:
#   fast      unit and physics checks, seconds
#   unit      one source file (or a few) of one folder, in process; the test name
#             says which: core_<room>_<what>, proto_<what>, state_<what>, serve_<what>
#   physics   validation cases of docs/model.md §13
#   regress   end-to-end runs with stated tolerances
#   long      minutes; registered when DUST_LONG_TESTS is ON
#   integration  the command-line programs, black box
#   stability the hard-case suite (with fast or long)
#   daemon    the job server and client, black box (with fast or long)
#   fuzz      the protocol decoder's fuzz corpus, replayed (with fast)
#   campaign  campaigns: expand, report, through the daemon (with fast or long)
#   slurm     the Slurm executor and job script on a real one-node Slurm (root)
#   gpu-host  the device engine's algorithms on the host (with fast)
#   gpu       the CUDA engine on a GPU; skipped where none is visible
#   layering  every #include against the table LAYERS (with fast)
# A test's TIMEOUT guards against a hang; it never asserts a speed.  A build
# with the sanitizers runs five to ten times slower, so there every timeout
# is DUST_TIMEOUT_SCALE times the one a test states (the Release value).
if(DUST_SANITIZE)
  set(DUST_TIMEOUT_SCALE 4)
else()
  set(DUST_TIMEOUT_SCALE 1)
endif()

function(dust_add_test name src)
  cmake_parse_arguments(T "" "TIMEOUT" "LABELS;LIBS" ${ARGN})
  add_executable(${name} ${src})
  # tests/testlib.h, and support/: the scene helpers tests and bench/ share
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests ${PROJECT_SOURCE_DIR}/support)
  # OpenMP for tests that run several simulations at once (the engine has its own threads)
  target_link_libraries(${name} PRIVATE dustcore OpenMP::OpenMP_C ${T_LIBS})
  add_test(NAME ${name} COMMAND ${name})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  math(EXPR T_TIMEOUT "${T_TIMEOUT} * ${DUST_TIMEOUT_SCALE}")
  # Sleeping (not spinning) OpenMP waits for the tests' own OpenMP loops: the
  # test machine's cores are shared with other tests.
  set_tests_properties(${name} PROPERTIES LABELS "${T_LABELS}" TIMEOUT ${T_TIMEOUT}
                       ENVIRONMENT "OMP_WAIT_POLICY=passive")
endfunction()

add_subdirectory(unit)
add_subdirectory(physics)
add_subdirectory(gpu)
add_subdirectory(search)
add_subdirectory(layering)
add_subdirectory(tools)
if(NOT DUST_CORE_ONLY)
  add_subdirectory(cli)
  add_subdirectory(regress)
  add_subdirectory(proto)
  add_subdirectory(integration)
  add_subdirectory(stability)
  add_subdirectory(checkpoint)
  add_subdirectory(daemon)
  add_subdirectory(campaign)
  add_subdirectory(slurm)
  add_subdirectory(fuzz)
endif()
