pickahead_test(test_planner test_planner.cpp)
target_link_libraries(test_planner PRIVATE pickahead_test_common pickahead::planning)

# Planning with the simulator as the model: the planner on a SimRobot.
pickahead_test(test_planning_sim test_simulator_planning.cpp)
target_link_libraries(test_planning_sim PRIVATE pickahead::planning pickahead::sim)
target_include_directories(test_planning_sim PRIVATE ${PROJECT_SOURCE_DIR}/tests/sim)

# M as the proposer and T as the model (LibTorch): one binary, one process.
pickahead_torch_test(planning_learned test_planning_learned test_planning_models.cpp)
target_link_libraries(test_planning_learned PRIVATE pickahead_test_common pickahead::planning_learned)
# The checks every config schema must pass.
target_include_directories(test_planner PRIVATE ${PROJECT_SOURCE_DIR}/tests/core)
