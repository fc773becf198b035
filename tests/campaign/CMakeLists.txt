# tests/campaign -- campaigns as black boxes.  Each test is a POSIX shell
# script run as `sh SCRIPT DUSTDEMD DUSTDEM SOURCE_DIR` (helpers: lib.sh, on
# top of tests/daemon/lib.sh); check_report.py recomputes every number of a
# report from the result.json files; tiny.json is the test campaign (8 runs
# of well under a second each).
#   expand_report  dustdemd campaign expand / report without a daemon: bad
#                  files refused, idempotent expand, partial and full reports
#                  checked number by number, no gnuplot, a misplaced result
function(dust_campaign_test name labels timeout)
  add_test(NAME campaign_${name}
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/${name}.sh $<TARGET_FILE:dustdemd> $<TARGET_FILE:dustdem>
                   ${PROJECT_SOURCE_DIR})
  set_tests_properties(campaign_${name} PROPERTIES LABELS "campaign;${labels}" TIMEOUT ${timeout}
                       ENVIRONMENT "OMP_WAIT_POLICY=passive")
endfunction()

dust_campaign_test(expand_report "integration;fast" 180)
