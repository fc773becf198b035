# libdustwatchcmd: `dustdemd plot` and `dustdemd render` (watch_cmd.h): the
# pictures of a run folder.  Uses state/ (checkpoints, snapshots) and
# libdustreport (the diagnostics figures and the gnuplot runner, shared
# with the client's `dustdem plot`).
add_library(dustwatchcmd STATIC watch_cmd.c)
target_include_directories(dustwatchcmd PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dustwatchcmd PUBLIC duststate dustreport)
