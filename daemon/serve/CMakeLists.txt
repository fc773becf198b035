# libdustserve: `dustdemd serve`, the job server (see ../CMakeLists.txt).
add_library(dustserve STATIC
  serve.c
  jobs.c
  campaigns.c
  workers.c
  store.c
  events.c
  log.c
  curve.c
)
target_include_directories(dustserve PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dustserve PUBLIC duststate PkgConfig::ZMQ Threads::Threads)
