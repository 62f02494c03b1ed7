add_library(pickahead_experiments table_one.cpp box_and_blocks.cpp grasp_rate.cpp failure_log.cpp learning_curve.cpp
                                  transition_metrics.cpp prediction_step_analysis.cpp random_horizon.cpp physics_check.cpp)
add_library(pickahead::experiments ALIAS pickahead_experiments)
target_link_libraries(pickahead_experiments PUBLIC pickahead::agent pickahead::prediction pickahead::sim pickahead::data pickahead::stats pickahead::plot nlohmann_json::nlohmann_json
                                            PRIVATE pickahead_warnings)

# Experiments with learned models (LibTorch through agent_learned and learning): a target of their own, so
# that pickahead::experiments and its tests stay LibTorch-free.
add_library(pickahead_experiments_learned scene_check.cpp transition_eval.cpp type_calibration.cpp prediction_sequence.cpp blind_grasp_diagnosis.cpp planning.cpp
                                          grasp_rate_vs_step.cpp registry.cpp timing.cpp generalisation.cpp physics_row3.cpp)
add_library(pickahead::experiments_learned ALIAS pickahead_experiments_learned)
target_link_libraries(pickahead_experiments_learned PUBLIC pickahead::experiments pickahead::learning pickahead::planning_learned
                                                    PRIVATE pickahead_warnings)
