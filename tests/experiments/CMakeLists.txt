pickahead_test(test_experiments test_box_and_blocks.cpp test_grasp_rate.cpp)
target_link_libraries(test_experiments PRIVATE pickahead_test_common pickahead::experiments pickahead::sim)

# Transition-model metrics, baselines and the picture grid: LibTorch-free.
pickahead_test(test_transition_metrics test_transition_metrics.cpp)
target_link_libraries(test_transition_metrics PRIVATE pickahead::experiments)
