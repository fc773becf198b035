# tests/unit
dust_add_test(core_aggregates_cpe test_cpe.c LABELS "fast;unit" TIMEOUT 120)
dust_add_test(core_fragments test_fragments.c LABELS "fast;unit" TIMEOUT 60)
dust_add_test(core_job_outcome test_outcome.c LABELS "fast;unit" TIMEOUT 120)
dust_add_test(core_job_collision test_collision_setup.c LABELS "fast;unit" TIMEOUT 120)
dust_add_test(core_engine_state test_state.c LABELS "fast;unit" TIMEOUT 120)
dust_add_test(core_aggregates test_aggregates.c LABELS "fast;unit" TIMEOUT 300)
# the material presets pinned to their documented sources
dust_add_test(core_effects_presets test_presets.c LABELS "fast;unit" TIMEOUT 30)
# every instruction-set level of the contact pass against the per-slot reference
dust_add_test(core_engine_isa test_kernels.c LABELS "fast;unit" TIMEOUT 300)
# the throttle switching between the team and one thread changes no bit
dust_add_test(core_engine_throttle test_throttle.c LABELS "fast;unit" TIMEOUT 300)
# the relaxation to rest and the compressed method (issue 24), with the state hash of
# scenes without the new keys pinned to the build before them
dust_add_test(core_aggregates_compressed test_compressed.c LABELS "fast;unit" LIBS dustproto TIMEOUT 120)
# the large-array allocator of the engine (huge pages): sizes, alignment, zeroing, overflow
dust_add_test(core_engine_mem test_mem.c LABELS "fast;unit" TIMEOUT 60)
