pickahead_test(test_agent test_baseline_policies.cpp test_acting_loop.cpp)
target_link_libraries(test_agent PRIVATE pickahead_test_common pickahead::agent)

# LibTorch tests of the learned policies and the lower confidence bound: one binary, one process
# (~0.7 s start-up each).
pickahead_torch_test(agent_learned test_learned_policies test_learned_policies.cpp test_lower_confidence_bound.cpp)
target_link_libraries(test_learned_policies PRIVATE pickahead_test_common pickahead::agent_learned)
# The checks every config schema must pass.
target_include_directories(test_learned_policies PRIVATE ${PROJECT_SOURCE_DIR}/tests/core)
