# libdustcampaigncmd: `dustdemd campaign expand|report` (see ../CMakeLists.txt).
add_library(dustcampaigncmd STATIC campaign_cmd.c)
target_include_directories(dustcampaigncmd PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dustcampaigncmd PUBLIC duststate dustreport)
