# tests/unit
dust_add_test(test_cpe test_cpe.c LABELS fast TIMEOUT 120)
dust_add_test(test_fragments test_fragments.c LABELS fast TIMEOUT 60)
dust_add_test(test_outcome test_outcome.c LABELS fast TIMEOUT 120)
dust_add_test(test_collision_setup test_collision_setup.c LABELS fast TIMEOUT 120)
dust_add_test(test_state test_state.c LABELS fast TIMEOUT 120)
dust_add_test(test_aggregates test_aggregates.c LABELS fast TIMEOUT 300)
# the material presets pinned to their documented sources
dust_add_test(test_presets test_presets.c LABELS fast TIMEOUT 30)
# every instruction-set level of the contact pass against the per-slot reference
dust_add_test(test_kernels test_kernels.c LABELS fast TIMEOUT 300)
target_include_directories(test_kernels PRIVATE ${PROJECT_SOURCE_DIR}/tests/physics)
# the throttle switching between the team and one thread changes no bit
dust_add_test(test_throttle test_throttle.c LABELS fast TIMEOUT 300)
target_include_directories(test_throttle PRIVATE ${PROJECT_SOURCE_DIR}/tests/physics)
