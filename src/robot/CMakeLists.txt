add_library(pickahead_robot robot.cpp action_height.cpp gripper.cpp)
add_library(pickahead::robot ALIAS pickahead_robot)
target_link_libraries(pickahead_robot PUBLIC pickahead::image PRIVATE pickahead_warnings)
