pickahead_test(test_agent test_baseline_policies.cpp test_acting_loop.cpp test_planner.cpp)
target_link_libraries(test_agent PRIVATE pickahead_test_common pickahead::agent)

# LibTorch tests of the reward maps, their uncertainty and the learned policies: one binary, one process
# (~0.7 s start-up each).
add_executable(test_reward_maps test_reward_maps.cpp test_reward_map_config.cpp test_learned_policies.cpp
                                test_lower_confidence_bound.cpp test_reward_uncertainty.cpp test_transition_predictor.cpp
                                test_baseline_predictors.cpp test_planning_models.cpp)
target_link_libraries(test_reward_maps PRIVATE pickahead::agent_learned GTest::gtest_main pickahead_warnings)
# The checks every config schema must pass.
target_include_directories(test_reward_maps PRIVATE ${PROJECT_SOURCE_DIR}/tests/core)
add_test(NAME agent_reward_maps COMMAND test_reward_maps)
# Passive OpenMP waiting: with spinning threads, tests slow down 5-20x while other processes load the cores.
set_tests_properties(agent_reward_maps PROPERTIES TIMEOUT 120 ENVIRONMENT OMP_WAIT_POLICY=PASSIVE)

# Planning with the simulator as the model: the agent's planner on a SimRobot.
pickahead_test(test_agent_sim test_simulator_planning.cpp)
target_link_libraries(test_agent_sim PRIVATE pickahead::agent pickahead::sim)
target_include_directories(test_agent_sim PRIVATE ${PROJECT_SOURCE_DIR}/tests/sim)
