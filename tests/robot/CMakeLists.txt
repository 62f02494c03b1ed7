pickahead_test(test_robot test_action_height.cpp test_robot.cpp test_gripper.cpp)
target_link_libraries(test_robot PRIVATE pickahead::robot)
# The checks every config schema must pass.
target_include_directories(test_robot PRIVATE ${PROJECT_SOURCE_DIR}/tests/core)
