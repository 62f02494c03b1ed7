add_library(pickahead_experiments box_and_blocks.cpp grasp_rate.cpp plot.cpp learning_curve.cpp transition_metrics.cpp)
add_library(pickahead::experiments ALIAS pickahead_experiments)
target_link_libraries(pickahead_experiments PUBLIC pickahead::agent pickahead::sim pickahead::data nlohmann_json::nlohmann_json
                                            PRIVATE pickahead_warnings)
