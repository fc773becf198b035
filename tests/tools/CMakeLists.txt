# tests/tools -- the statistics of the bench tables against known values
# (bench/sensitivity_stats.py: Wilson intervals, Fisher's exact test; docs/sensitivity.md).
add_test(NAME sensitivity_stats COMMAND python3 ${PROJECT_SOURCE_DIR}/bench/sensitivity_stats.py --self-test)
set_tests_properties(sensitivity_stats PROPERTIES LABELS "fast;tools" TIMEOUT 60)
