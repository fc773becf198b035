# libduststate: the files of a job folder (see ../CMakeLists.txt).  Reused by
# run/, serve/, bench/checkpoint.c and tests/checkpoint.
add_library(duststate STATIC
  files.c
  fault.c
  hold.c
  h5io.c
  checkpoint.c
  snapshot.c
  final.c
  progress.c
  progress_file.c
  particles.c
  diagnostics.c
)
target_include_directories(duststate PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(duststate PUBLIC dustcli dustproto dustcore hdf5::hdf5 Threads::Threads)
# Provenance recorded in every checkpoint (informational, never checked).
target_compile_definitions(duststate PRIVATE
  DUSTDEMD_BUILD_INFO="${CMAKE_C_COMPILER_ID} ${CMAKE_C_COMPILER_VERSION}, ${CMAKE_BUILD_TYPE}, HDF5 ${HDF5_VERSION}")
