pickahead_test(test_experiments test_box_and_blocks.cpp test_grasp_rate.cpp test_table_one.cpp test_physics_check.cpp)
target_link_libraries(test_experiments PRIVATE pickahead_test_common pickahead::experiments pickahead::sim)

# Transition-model metrics, baselines and the picture grid: LibTorch-free.
pickahead_test(test_transition_metrics test_transition_metrics.cpp)
target_link_libraries(test_transition_metrics PRIVATE pickahead::experiments)

# The analysis of grasps over the prediction step (Fig. 7, eq. 9) and the random horizon: LibTorch-free.
pickahead_test(test_prediction_step_analysis test_prediction_step_analysis.cpp)
target_link_libraries(test_prediction_step_analysis PRIVATE pickahead::experiments)

# The grasp-rate-over-step experiment end to end with tiny models (LibTorch: one process for the suite).
add_executable(test_experiments_learned test_grasp_rate_vs_step.cpp test_type_calibration.cpp test_registry.cpp test_timing.cpp test_generalisation.cpp)
target_include_directories(test_experiments_learned PRIVATE ${PROJECT_SOURCE_DIR}/tests/core)  # config_schema_checks.hpp
target_link_libraries(test_experiments_learned PRIVATE pickahead_test_common pickahead::experiments_learned
                                                       GTest::gtest_main pickahead_warnings)
add_test(NAME experiments_learned COMMAND test_experiments_learned)
set_tests_properties(experiments_learned PROPERTIES TIMEOUT 120 ENVIRONMENT OMP_WAIT_POLICY=PASSIVE)
