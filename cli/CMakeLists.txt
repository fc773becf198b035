# libdustcli: the command-line helpers that dustdem (client/) and dustdemd
# (daemon/) share -- option tables and their parser, thousands separators
# (dustcli.h).  libc and libm only; it depends on no other room.
add_library(dustcli STATIC opts.c number.c)
target_include_directories(dustcli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dustcli PUBLIC m)
