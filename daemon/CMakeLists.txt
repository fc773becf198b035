# dustdemd: the daemon / runner executable.  Verbs are dispatched from a table
# in main.c; `run` (run.c) runs one scene in the foreground.
add_executable(dustdemd
  main.c
  run.c
  progress.c
  files.c
)
target_link_libraries(dustdemd PRIVATE dustproto dustcore)
