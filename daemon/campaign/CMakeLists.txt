# libdustcampaigncmd: `dustdemd campaign expand|report|next` (see ../CMakeLists.txt).
add_library(dustcampaigncmd STATIC campaign_cmd.c search_next.c)
target_include_directories(dustcampaigncmd PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dustcampaigncmd PUBLIC duststate dustreport)
