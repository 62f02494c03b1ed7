# Picking without looking (paper III-E). The prediction rule and the object-removed baseline are
# LibTorch-free (pickahead::prediction); T as the loop's state predictor (sigma_s, Sigma^2, the masked
# patch), the non-learned predictors and the prediction config need LibTorch (pickahead::prediction_learned).
add_library(pickahead_prediction object_removed.cpp)
add_library(pickahead::prediction ALIAS pickahead_prediction)
target_link_libraries(pickahead_prediction PUBLIC pickahead::agent PRIVATE pickahead_warnings)

add_library(pickahead_prediction_learned transition_predictor.cpp baseline_predictors.cpp prediction_config.cpp)
add_library(pickahead::prediction_learned ALIAS pickahead_prediction_learned)
target_link_libraries(pickahead_prediction_learned PUBLIC pickahead::prediction pickahead::models PRIVATE pickahead_warnings)
