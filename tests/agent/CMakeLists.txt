pickahead_test(test_agent test_baseline_policies.cpp)
target_link_libraries(test_agent PRIVATE pickahead::agent)
