# tests/stability -- the hard-case suite (issue 5 item 4).  Each test names
# the invariant it checks in its header.  Labels: stability plus fast
# (seconds; in the default suite) or long (minutes; registered when
# DUST_LONG_TESTS is ON).
function(dust_stability_test name src)
  dust_add_test(${name} ${src} ${ARGN})
endfunction()

dust_stability_test(stability_fragmentation test_fragmentation.c LABELS stability fast TIMEOUT 120)
dust_stability_test(stability_grazing test_grazing.c LABELS stability fast TIMEOUT 120)
dust_stability_test(stability_chatter test_chatter.c LABELS stability fast TIMEOUT 60)
dust_stability_test(stability_unequal_radii test_unequal_radii.c LABELS stability fast TIMEOUT 60)
dust_stability_test(stability_step_limit test_step_limit.c LABELS stability fast TIMEOUT 120)
dust_stability_test(stability_materials test_materials.c LABELS stability fast TIMEOUT 120)
dust_stability_test(stability_overlap test_overlap.c LABELS stability fast TIMEOUT 60)
dust_stability_test(stability_creation test_creation.c LABELS stability fast TIMEOUT 60)
if(DUST_LONG_TESTS)
  dust_stability_test(stability_resting test_resting.c LABELS stability long TIMEOUT 900)
endif()
