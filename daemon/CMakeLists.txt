# dustdemd: the daemon / runner executable, in three rooms whose
# dependencies point one way (serve/, run/ and campaign/ use state/, never the reverse;
# serve/, run/ and campaign/ never use each other):
#
#   state/  the files of a job folder: atomic writes and locks (files.c),
#           injected faults for tests (fault.c), HDF5 checkpoints
#           (checkpoint.c, h5io.c), snapshots + XDMF (snapshot.c) and the
#           progress/status numbers (progress.c).  Library duststate; HDF5
#           is a dependency of this room only (core/ and proto/ never see it).
#   run/    the foreground runner: `dustdemd run` (run.c, run_args.c) and
#           `dustdemd inspect` (inspect.c).
#   serve/  the job server `dustdemd serve`: event loop and dispatch
#           (serve.c), options (config.c), request handlers (on_jobs.c,
#           on_campaigns.c), events (on_events.c), signals, retention and
#           the tick (cron.c), job table (jobs.c), workers (workers.c), disk writer (store.c), mailbox
#           (events.c), log (log.c), CURVE keys and ZAP handler (curve.c).
#           Adds ZeroMQ and threads.
#   watch/  pictures of a run folder: `dustdemd plot` (diagnostics figures)
#           and `dustdemd render` (cross-sections of its states).
#   campaign/  campaigns without a daemon: `dustdemd campaign expand`
#           (one scene per run) and `dustdemd campaign report` (the report
#           of libdustreport from the runs' result.json files).
#
# main.c is the table of verbs; exit_status.h the exit statuses every verb
# shares.
add_subdirectory(state)
add_subdirectory(run)
add_subdirectory(serve)
add_subdirectory(campaign)
add_subdirectory(watch)

add_executable(dustdemd main.c)
target_include_directories(dustdemd PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dustdemd PRIVATE dustrun dustserve dustcampaigncmd dustwatchcmd)
