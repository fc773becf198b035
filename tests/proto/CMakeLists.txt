# tests/proto -- the scene and result formats (round trips, malformed input).
dust_add_test(proto_scene test_scene.c LABELS "fast;proto;unit" LIBS dustproto)
target_compile_definitions(proto_scene PRIVATE DUST_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
dust_add_test(proto_result test_result.c LABELS "fast;proto;unit" LIBS dustproto)
dust_add_test(proto_messages test_messages.c LABELS "fast;proto;unit" LIBS dustproto)
target_compile_definitions(proto_messages PRIVATE DUST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
dust_add_test(proto_campaign test_campaign.c LABELS "fast;proto;unit" LIBS dustproto)
target_compile_definitions(proto_campaign PRIVATE DUST_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
dust_add_test(proto_particles_csv test_particles_csv.c LABELS "fast;proto;unit" LIBS dustproto)
