# tests/integration -- dustdemd as a black box.  Each test is a POSIX shell
# script run as `sh SCRIPT DUSTDEMD SOURCE_DIR`; lib.sh holds the shared
# helpers (temporary directory, failure reporting, result.json key checks).
set(DUST_INTEGRATION_SCRIPTS
  cli_basics
  run_pair
  bad_scene
  run_collision
  threads_identical
  aggregate_files
  engines
  watch
)
math(EXPR DUST_INTEGRATION_TIMEOUT "300 * ${DUST_TIMEOUT_SCALE}")
foreach(t ${DUST_INTEGRATION_SCRIPTS})
  add_test(NAME integration_${t}
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/${t}.sh $<TARGET_FILE:dustdemd> ${PROJECT_SOURCE_DIR})
  set_tests_properties(integration_${t} PROPERTIES LABELS integration TIMEOUT ${DUST_INTEGRATION_TIMEOUT})
endforeach()
# docs/scene.md and docs/materials.md hold what dustdemd prints (docs/generate.sh): stale docs fail
add_test(NAME docs_current COMMAND sh ${PROJECT_SOURCE_DIR}/docs/generate.sh --check $<TARGET_FILE:dustdemd>)
set_tests_properties(docs_current PROPERTIES LABELS "integration;fast" TIMEOUT 60)
