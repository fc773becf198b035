# tests/slurm -- the Slurm executor and the job script against a real
# single-node Slurm (deploy/slurm/local-cluster.sh: Debian's slurm-wlm 22.05
# and munge, all state under build/slurm-cluster, every request on
# 127.0.0.1).  Label "slurm".  The fixture slurm_cluster brings the cluster
# up before the first of them and down after the last; they share it one at
# a time (RESOURCE_LOCK: a node set DOWN by one test would hit the others).
# Without root the cluster cannot start: the fixture and every test are
# then skipped (exit 77).  Each script runs as
# `sh SCRIPT DUSTDEMD DUSTDEM SOURCE_DIR CLUSTER_DIR` (lib.sh).
#   roundtrip   submit, status, result equal to dustdemd run; hostile names,
#               ids and sbatch arguments; refused options; cancel = scancel
#   timelimit   USR1 before the time limit (scancel --batch --signal=USR1):
#               checkpoint, self-requeue, continue; twice; same result
#   nodefail    node DOWN mid-job then RESUME: requeued, resumes from the
#               newest checkpoint; same result
#   slurmd      slurmd killed with SIGKILL: node DOWN, job requeued while the
#               old copy runs on; one writer (the folder lock); same result
#   restart     the daemon killed with SIGKILL while jobs run, restarted:
#               re-adopted (also across the sbatch/record window), never
#               duplicated; same results
#   array       deploy/slurm/campaign.sh: an array job over run folders, one
#               task requeued by USR1; same results; status; report
#   remnant     a "job": ID remnant runs to done (dustdemd run --state); "path"
#               refused at submit and by the run, no byte of the file shown;
#               --max-particles checked by the run once the remnant is read
#   failure     bad input and a failing simulation end failed with the run's
#               message, never requeued; a job that cannot run is retried
#               --slurm-retries times, then failed
#   foreign     a Slurm job id that now belongs to another job (another
#               comment) is not followed, and never scancelled (fake squeue
#               and scontrol on PATH in front of the real ones: fake.sh)
#   queued      cancelling a queued job whose Slurm job runs (left by a
#               stopped server) scancels that Slurm job
#   listing     a blank squeue listing submits nothing twice (scontrol
#               confirms); a second live Slurm job of a job is cancelled
#   calibrate   --slurm-time auto: the fixed rate until 3 jobs are done, then
#               the rate measured on them (the limit sbatch gets, from the
#               recorded figures)
#   search      a threshold-search campaign: each chosen run a Slurm job, the
#               same runs, x and outcomes as through the local executor
# Without a cluster (label fast): test_slurm_cmd, the checker of
# --slurm-sbatch-args and the reading of squeue and scontrol output.
set(DUST_SLURM_CLUSTER ${CMAKE_BINARY_DIR}/slurm-cluster)
set(DUST_LOCAL_CLUSTER ${PROJECT_SOURCE_DIR}/deploy/slurm/local-cluster.sh)

# up: skipped (77) when not root, as the tests then are
add_test(NAME slurm_cluster_up
         COMMAND sh -c "[ \"$(id -u)\" -eq 0 ] || { echo 'not root: the Slurm tests are skipped'; exit 77; }; bash '${DUST_LOCAL_CLUSTER}' up '${DUST_SLURM_CLUSTER}'")
set_tests_properties(slurm_cluster_up PROPERTIES FIXTURES_SETUP slurm_cluster RESOURCE_LOCK slurm_cluster
                     LABELS slurm SKIP_RETURN_CODE 77 TIMEOUT 300)
add_test(NAME slurm_cluster_down
         COMMAND sh -c "[ -f '${DUST_SLURM_CLUSTER}/etc/slurm.conf' ] || exit 0; bash '${DUST_LOCAL_CLUSTER}' down '${DUST_SLURM_CLUSTER}'")
set_tests_properties(slurm_cluster_down PROPERTIES FIXTURES_CLEANUP slurm_cluster RESOURCE_LOCK slurm_cluster
                     LABELS slurm TIMEOUT 120)

# dust_slurm_test(NAME TIMEOUT [LONG]): LONG tests (a minute or more: Slurm's
# own timeouts and a run hit mid-way) are labelled "long" as well and are
# registered only with DUST_LONG_TESTS (off in the ASan/UBSan build, where a
# run is several times slower: there the server's paths -- submission,
# adoption, hostile input, failures -- are checked by the others).
function(dust_slurm_test name timeout)
  set(labels slurm)
  if(ARGN STREQUAL "LONG")
    if(NOT DUST_LONG_TESTS)
      return()
    endif()
    set(labels "slurm;long")
  endif()
  add_test(NAME slurm_${name}
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/${name}.sh $<TARGET_FILE:dustdemd> $<TARGET_FILE:dustdem>
                   ${PROJECT_SOURCE_DIR} ${DUST_SLURM_CLUSTER})
  set_tests_properties(slurm_${name} PROPERTIES LABELS "${labels}" TIMEOUT ${timeout} SKIP_RETURN_CODE 77
                       FIXTURES_REQUIRED slurm_cluster RESOURCE_LOCK slurm_cluster
                       ENVIRONMENT "OMP_WAIT_POLICY=passive")
endfunction()

dust_slurm_test(roundtrip 300)
dust_slurm_test(timelimit 400 LONG)
dust_slurm_test(nodefail 400 LONG)
dust_slurm_test(slurmd 600 LONG)
dust_slurm_test(restart 400)
dust_slurm_test(failure 300)
dust_slurm_test(remnant 300)
dust_slurm_test(array 300 LONG)
dust_slurm_test(foreign 300)
dust_slurm_test(queued 300)
dust_slurm_test(listing 300)
dust_slurm_test(search 300)
dust_slurm_test(calibrate 400)

dust_add_test(serve_slurm_cmd test_slurm_cmd.c LABELS "fast;daemon;unit" LIBS dustserve TIMEOUT 60)
target_include_directories(serve_slurm_cmd PRIVATE ${PROJECT_SOURCE_DIR}/daemon/serve)
