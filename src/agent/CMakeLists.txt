# The loop and the policies. The acting loop, Observation, the Policy interface and the baseline policies
# are LibTorch-free (pickahead::agent); the learned policies over M's reward maps, with the lower
# confidence bound, and the policy registry need LibTorch (pickahead::agent_learned).
add_library(pickahead_agent acting_loop.cpp baseline_policies.cpp)
add_library(pickahead::agent ALIAS pickahead_agent)
target_link_libraries(pickahead_agent PUBLIC pickahead::robot PRIVATE pickahead_warnings)

add_library(pickahead_agent_learned learned_policy.cpp map_candidates.cpp choose_from_maps.cpp policy_registry.cpp)
add_library(pickahead::agent_learned ALIAS pickahead_agent_learned)
target_link_libraries(pickahead_agent_learned PUBLIC pickahead::agent pickahead::rewards PRIVATE pickahead_warnings)
