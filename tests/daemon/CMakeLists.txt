# tests/daemon -- dustdemd serve and dustdem as black boxes: real daemon
# processes on ipc:// sockets (and 127.0.0.1 with a free port for CURVE) in
# temporary state directories.  Each test is a POSIX shell script run as
# `sh SCRIPT DUSTDEMD DUSTDEM SOURCE_DIR [HELPER]` (helpers: lib.sh).
#   roundtrip  submit -> status -> watch -> result, bitwise equal to dustdemd run
#   jobs       idempotent submit, conflicts, queueing and priority, cancel, list
#   lock       one daemon per state directory; unreachable daemon; config file
#   curve      CURVE + ZAP: listed key in, unknown key and plain client out
#   engines    --engines and the scene key engine: refused at submit, gpu-host runs
#   hostile    thousands of bad messages (hostile.c): all answered, nothing changed
#   latency    status round-trip times while a job runs (latency.c), printed
#   remnant    a finished job's final state collided again ("method": "file", "job": ID)
#   paths      "path" scenes refused at submit (jobs, campaigns; no file byte comes
#              back), dustdemd run --state, --max-particles for remnants
#   decidable  the stopping rule's ETA in status --json, status, the job table and watch
#   cancel_race   a cancel that arrives after the run finished: the job is done, its result served
#   campaign_store  a campaign cancel whose state.json write fails, retried: success, state.json rewritten
#   unread     a client that never reads 800 replies (unread.c): the daemon's memory stays bounded
#   retention  --retain-finished-count/-seconds: finished jobs beyond the limit
#              archived, a campaign's kept, the table bounded, a restart agrees
#   jobs_index the job table's index by id (jobs_index.c, a unit test)
#   search     a threshold-search campaign (issue 20) to done; SIGKILL mid-search, restart: the same runs,
#              x and outcomes; cancel; bad search blocks refused naming the field
#   restart    SIGKILL and SIGTERM while a job runs; resume; same result (long)
add_executable(daemon_hostile hostile.c)
target_link_libraries(daemon_hostile PRIVATE dustproto PkgConfig::ZMQ)
add_executable(daemon_latency latency.c)
add_executable(daemon_jobs_index jobs_index.c)
target_link_libraries(daemon_jobs_index PRIVATE dustserve)
add_test(NAME daemon_jobs_index COMMAND daemon_jobs_index)
set_tests_properties(daemon_jobs_index PROPERTIES LABELS "daemon;fast;unit" TIMEOUT 60)
target_link_libraries(daemon_latency PRIVATE dustclient)
add_executable(daemon_unread unread.c)
target_link_libraries(daemon_unread PRIVATE PkgConfig::ZMQ)

function(dust_daemon_test name labels timeout)
  add_test(NAME daemon_${name}
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/${name}.sh $<TARGET_FILE:dustdemd> $<TARGET_FILE:dustdem>
                   ${PROJECT_SOURCE_DIR} ${ARGN})
  math(EXPR scaled "${timeout} * ${DUST_TIMEOUT_SCALE}")
  set_tests_properties(daemon_${name} PROPERTIES LABELS "daemon;${labels}" TIMEOUT ${scaled}
                       ENVIRONMENT "OMP_WAIT_POLICY=passive")
endfunction()

dust_daemon_test(roundtrip fast 120)
dust_daemon_test(diagnostics fast 180)
dust_daemon_test(jobs fast 180)
dust_daemon_test(lock fast 60)
dust_daemon_test(curve fast 60)
dust_daemon_test(engines fast 180)
dust_daemon_test(hostile fast 180 $<TARGET_FILE:daemon_hostile>)
dust_daemon_test(latency fast 120 $<TARGET_FILE:daemon_latency>)
dust_daemon_test(remnant fast 120)
dust_daemon_test(paths fast 120)
dust_daemon_test(decidable fast 120)
dust_daemon_test(cancel_race fast 180)
dust_daemon_test(campaign_store fast 180)
dust_daemon_test(unread fast 600 $<TARGET_FILE:daemon_unread>)
dust_daemon_test(retention fast 300)
dust_daemon_test(search fast 300)
if(DUST_LONG_TESTS)
  dust_daemon_test(restart long 300)
endif()
