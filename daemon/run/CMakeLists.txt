# libdustrun: `dustdemd run` and `dustdemd inspect` (see ../CMakeLists.txt).
add_library(dustrun STATIC
  run.c
  run_args.c
  inspect.c
  materials.c
)
target_include_directories(dustrun PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dustrun PUBLIC duststate)
