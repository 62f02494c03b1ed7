# M's reward maps over R rotations (fully convolutional, only the cells in the bin, incremental after a
# patch) and the reward uncertainty sigma_a of eq. 6 (Sigma^2 pushed through M's gradient).
add_library(pickahead_rewards reward_maps.cpp reward_map_cells.cpp reward_map_compute.cpp reward_map_cache.cpp
                              reward_uncertainty.cpp variance_sampler.cpp reward_variance_maps.cpp)
add_library(pickahead::rewards ALIAS pickahead_rewards)
target_link_libraries(pickahead_rewards PUBLIC pickahead::models pickahead::robot PRIVATE pickahead_warnings)
