add_library(pickahead_sim sim_config.cpp object_sets.cpp scene_xml.cpp depth_renderer.cpp contact_filter.cpp sim_world.cpp stepper.cpp
                          sim_robot.cpp scene_filling.cpp saved_states.cpp camera_images.cpp actions.cpp robot_factory.cpp
                          arranged_scenes.cpp contact_sensing.cpp)
add_library(pickahead::sim ALIAS pickahead_sim)
target_link_libraries(pickahead_sim PUBLIC pickahead::robot PRIVATE mujoco::mujoco pickahead_warnings)
