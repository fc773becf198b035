# tests/unit
dust_add_test(test_cpe test_cpe.c LABELS fast TIMEOUT 120)
dust_add_test(test_fragments test_fragments.c LABELS fast TIMEOUT 60)
dust_add_test(test_outcome test_outcome.c LABELS fast TIMEOUT 120)
dust_add_test(test_collision_setup test_collision_setup.c LABELS fast TIMEOUT 120)
dust_add_test(test_state test_state.c LABELS fast TIMEOUT 120)
dust_add_test(test_aggregates test_aggregates.c LABELS fast TIMEOUT 300)
