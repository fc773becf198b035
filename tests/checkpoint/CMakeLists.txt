# tests/checkpoint -- checkpoint and restart (docs/checkpoint.md).  Labels:
# "checkpoint" and "fast" (seconds) or "long".  state_checkpoint is the
# in-process file round trip; the shell scripts drive real dustdemd
# processes, run as `sh SCRIPT DUSTDEMD SOURCE_DIR CKPT_TOOL` (lib.sh);
# ckpt_tool damages files in precise ways and checks XDMF sidecars.
dust_add_test(state_checkpoint test_checkpoint.c LABELS "checkpoint;fast;unit" LIBS duststate)
# HDF5's own leak on a corrupt-file error path (lsan.supp says which)
set(DUST_CKPT_LSAN "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")
set_property(TEST state_checkpoint APPEND PROPERTY ENVIRONMENT "${DUST_CKPT_LSAN}")
# particle sets read from snapshots, checkpoints and job folders (daemon/state/particles.c)
dust_add_test(state_particles test_particles.c LABELS "checkpoint;fast;unit" LIBS duststate)
set_property(TEST state_particles APPEND PROPERTY ENVIRONMENT "${DUST_CKPT_LSAN}")

add_executable(ckpt_tool ckpt_tool.c)
target_link_libraries(ckpt_tool PRIVATE hdf5::hdf5)

# script:label
set(DUST_CHECKPOINT_SCRIPTS
  continuation:fast
  crash_write:fast
  random_kill:fast
  corruption:fast
  disk_full:fast
  hold:fast
  signals:fast
  lock:fast
  progress:fast
  rotation:fast
  snapshots:fast
  threads:fast
  crafted:fast
  diagnostics:fast
  paraview:long
)
math(EXPR DUST_CKPT_TIMEOUT "300 * ${DUST_TIMEOUT_SCALE}")
foreach(entry ${DUST_CHECKPOINT_SCRIPTS})
  string(REPLACE ":" ";" parts ${entry})
  list(GET parts 0 t)
  list(GET parts 1 label)
  if(label STREQUAL "long" AND NOT DUST_LONG_TESTS)
    continue()
  endif()
  set(labels "checkpoint;${label}")
  if(t STREQUAL "paraview")
    list(APPEND labels slow)
  endif()
  add_test(NAME checkpoint_${t}
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/${t}.sh $<TARGET_FILE:dustdemd> ${PROJECT_SOURCE_DIR}
                   $<TARGET_FILE:ckpt_tool>)
  # 77: skipped (a tool the test needs, e.g. pvpython, is not installed)
  set_tests_properties(checkpoint_${t} PROPERTIES LABELS "${labels}" TIMEOUT ${DUST_CKPT_TIMEOUT} SKIP_RETURN_CODE 77
                       ENVIRONMENT "OMP_WAIT_POLICY=passive;${DUST_CKPT_LSAN}")
endforeach()
