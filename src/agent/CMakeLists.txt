add_library(pickahead_agent baseline_policies.cpp acting_loop.cpp object_removed.cpp planner.cpp simulator_planning_model.cpp)
add_library(pickahead::agent ALIAS pickahead_agent)
target_link_libraries(pickahead_agent PUBLIC pickahead::robot PRIVATE pickahead_warnings)

# Reward maps and learned policies over the manipulation model. They need LibTorch (reward_maps.cpp), so
# they are a target of their own: pickahead::agent and its users stay LibTorch-free.
add_library(pickahead_agent_learned reward_maps.cpp learned_policy.cpp reward_uncertainty.cpp transition_predictor.cpp
                                   policy_registry.cpp baseline_predictors.cpp prediction_config.cpp
                                   planning_models.cpp)
add_library(pickahead::agent_learned ALIAS pickahead_agent_learned)
target_link_libraries(pickahead_agent_learned PUBLIC pickahead::agent pickahead::models PRIVATE pickahead_warnings)
