# libdustreport: the report of a campaign (report.h) -- runs.csv, summary.csv,
# (a threshold search: threshold.csv and its figures, report_search.h),
# report.md and two gnuplot figures -- for the client and for dustdemd.
# Dependencies: proto/ (and through it cJSON) and libc; gnuplot is run as a
# child process when the figures are drawn, never linked.
add_library(dustreport STATIC report.c report_search.c report_util.c watch.c)
target_include_directories(dustreport PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dustreport PUBLIC dustproto dustsearch m)
