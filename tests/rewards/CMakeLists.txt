# LibTorch tests of the reward maps and their uncertainty sigma_a: one binary, one process.
pickahead_torch_test(rewards test_rewards test_reward_maps.cpp test_reward_map_config.cpp test_reward_uncertainty.cpp)
target_link_libraries(test_rewards PRIVATE pickahead_test_common pickahead::agent_learned)
# The checks every config schema must pass.
target_include_directories(test_rewards PRIVATE ${PROJECT_SOURCE_DIR}/tests/core)
