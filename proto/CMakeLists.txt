# libdustproto: scene, result and campaign formats (JSON), the protocol;
# encode/decode and validation.
# Depends on libdustcore and cJSON only; no sockets, no files.
add_library(dustproto STATIC
  json.c
  scene.c
  result.c
  messages.c
  campaign.c
  particles_csv.c
)
target_include_directories(dustproto PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dustproto PUBLIC dustcore cjson)
