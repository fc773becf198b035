# tests/regress
dust_add_test(test_early_stop test_early_stop.c LABELS regress TIMEOUT 600)
dust_add_test(test_collision_e2e test_collision_e2e.c LABELS regress TIMEOUT 600)
if(DUST_LONG_TESTS)
  dust_add_test(test_early_stop_long test_early_stop.c LABELS long TIMEOUT 3600)
  target_compile_definitions(test_early_stop_long PRIVATE EARLY_STOP_LONG)
endif()
