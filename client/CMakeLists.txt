# libdustclient (client.c: Lazy Pirate requests, CURVE keys) and the dustdem
# command (main.c, options.c, verbs_jobs.c, verbs_campaigns.c, print.c;
# plot.c: `dustdem plot`, the figures of a job).
# Dependencies: proto/, report/ (campaign reports, figures) and ZeroMQ only.
add_library(dustclient STATIC client.c)
target_include_directories(dustclient PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dustclient PUBLIC dustproto PkgConfig::ZMQ)

add_executable(dustdem main.c options.c verbs_jobs.c verbs_campaigns.c print.c plot.c)
target_link_libraries(dustdem PRIVATE dustclient dustcli dustreport)
