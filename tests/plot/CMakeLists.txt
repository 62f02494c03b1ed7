pickahead_test(test_plot test_plot.cpp)
target_link_libraries(test_plot PRIVATE pickahead::plot)
