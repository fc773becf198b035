# tests/campaign -- campaigns as black boxes.  Each test is a POSIX shell
# script run as `sh SCRIPT DUSTDEMD DUSTDEM SOURCE_DIR` (helpers: lib.sh, on
# top of tests/daemon/lib.sh); check_report.py recomputes every number of a
# report from the result.json files.  Test campaigns: tiny.json (8 runs of
# well under a second each), small.json (8 runs of about a second, so that
# the daemon can be killed mid-campaign).
#   expand_report  dustdemd campaign expand / report without a daemon: bad
#                  files refused, idempotent expand, partial and full reports
#                  checked number by number, no gnuplot, a misplaced result
#   daemon         through a real daemon: idempotent submit, conflicts, limits,
#                  order, SIGKILL mid-campaign and restart, runs.csv equal to
#                  expand_report's path but for wall times, status, disk policy,
#                  cancel
#   search_offline a threshold search without a server (`campaign next` rounds
#                  with known outcomes: finish orders, lost folders, void
#                  slots, refusals) and its report recomputed by check_search.py
#   bulk           a campaign of 1 000 runs written in group commits while the
#                  daemon answers (the store's bulk lane held half-way);
#                  SIGKILL mid-write loses no acknowledged job
function(dust_campaign_test name labels timeout)
  add_test(NAME campaign_${name}
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/${name}.sh $<TARGET_FILE:dustdemd> $<TARGET_FILE:dustdem>
                   ${PROJECT_SOURCE_DIR})
  math(EXPR scaled "${timeout} * ${DUST_TIMEOUT_SCALE}")
  set_tests_properties(campaign_${name} PROPERTIES LABELS "campaign;${labels}" TIMEOUT ${scaled}
                       ENVIRONMENT "OMP_WAIT_POLICY=passive")
endfunction()

dust_campaign_test(expand_report "integration;fast" 180)
dust_campaign_test(search_offline "integration;fast" 300)
dust_campaign_test(daemon "daemon;fast" 600)
dust_campaign_test(bulk "daemon;fast" 600)
