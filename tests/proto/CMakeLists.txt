# tests/proto -- the scene and result formats (round trips, malformed input).
dust_add_test(test_scene test_scene.c LABELS fast proto LIBS dustproto)
target_compile_definitions(test_scene PRIVATE DUST_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
dust_add_test(test_result test_result.c LABELS fast proto LIBS dustproto)
dust_add_test(test_messages test_messages.c LABELS fast proto LIBS dustproto)
target_compile_definitions(test_messages PRIVATE DUST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
dust_add_test(test_campaign test_campaign.c LABELS fast proto LIBS dustproto)
target_compile_definitions(test_campaign PRIVATE DUST_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
dust_add_test(test_particles_csv test_particles_csv.c LABELS fast proto LIBS dustproto)
