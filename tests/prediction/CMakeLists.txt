# LibTorch tests of T as the loop's predictor and of the non-learned predictors: one binary, one process.
pickahead_torch_test(prediction test_prediction test_transition_predictor.cpp test_baseline_predictors.cpp)
target_link_libraries(test_prediction PRIVATE pickahead_test_common pickahead::prediction_learned pickahead::agent_learned)
# The checks every config schema must pass.
target_include_directories(test_prediction PRIVATE ${PROJECT_SOURCE_DIR}/tests/core)
