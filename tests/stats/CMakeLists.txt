pickahead_test(test_stats test_summary.cpp test_polynomial.cpp)
target_link_libraries(test_stats PRIVATE pickahead::stats)
