# tests/physics -- the validation cases of docs/model.md §13.
# Each executable prints one "N passed, N failed" line; labels: physics plus
# fast (seconds) or long (minutes).
dust_add_test(physics_jkr test_jkr.c LABELS physics fast TIMEOUT 60)
dust_add_test(physics_headon test_headon.c LABELS physics fast TIMEOUT 120)
dust_add_test(physics_damped_threshold test_damped_threshold.c LABELS physics fast TIMEOUT 120)
dust_add_test(physics_oscillation test_oscillation.c LABELS physics fast TIMEOUT 60)
dust_add_test(physics_rolling test_rolling.c LABELS physics fast TIMEOUT 60)
dust_add_test(physics_sliding test_sliding.c LABELS physics fast TIMEOUT 60)
dust_add_test(physics_twisting test_twisting.c LABELS physics fast TIMEOUT 60)
dust_add_test(physics_correction test_correction.c LABELS physics fast TIMEOUT 60)
dust_add_test(physics_partial_effects test_partial_effects.c LABELS physics fast TIMEOUT 60)
dust_add_test(physics_frame test_frame.c LABELS physics fast TIMEOUT 60)
dust_add_test(physics_lifecycle test_lifecycle.c LABELS physics fast TIMEOUT 60)
dust_add_test(physics_hard_cases test_hard_cases.c LABELS physics fast TIMEOUT 60)
dust_add_test(physics_conservation test_conservation.c LABELS physics fast TIMEOUT 120)
add_test(NAME physics_damped_balance COMMAND physics_conservation damped_balance)
set_tests_properties(physics_damped_balance PROPERTIES LABELS "physics;fast" TIMEOUT 120)
dust_add_test(physics_determinism test_determinism.c LABELS physics fast TIMEOUT 120)
# Threads that spin at barriers starve when the cores are shared with other
# jobs (one test machine: 30 s instead of 0.4 s); sleeping waits keep it fast.
set_tests_properties(physics_determinism PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=passive")
dust_add_test(physics_silicate test_silicate.c LABELS physics fast TIMEOUT 120)
dust_add_test(physics_diagnostics test_diagnostics.c LABELS physics fast TIMEOUT 120)
