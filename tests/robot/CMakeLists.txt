pickahead_test(test_robot test_action_height.cpp test_robot.cpp test_gripper.cpp)
target_link_libraries(test_robot PRIVATE pickahead::robot)
