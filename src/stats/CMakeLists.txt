# Summary statistics and least-squares fits (standard library only).
add_library(pickahead_stats summary.cpp polynomial.cpp)
add_library(pickahead::stats ALIAS pickahead_stats)
target_include_directories(pickahead_stats PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(pickahead_stats PRIVATE pickahead_warnings)
