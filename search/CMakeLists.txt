# libdustsearch: the threshold search of issue 20 (search.h, docs/search.md):
# the grid posterior of a probit threshold, the chooser, the slot rule and the
# pooled fit.  libc and libm only: no I/O, no other room of the project.
add_library(dustsearch STATIC search.c)
target_include_directories(dustsearch PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dustsearch PUBLIC m)
