# Planning ahead (paper III-E end, IV-D). The tree search and the simulator as its model are LibTorch-free
# (pickahead::planning); M as the proposer and T as the model need LibTorch (pickahead::planning_learned).
add_library(pickahead_planning planner.cpp plan_tree.cpp simulator_planning_model.cpp)
add_library(pickahead::planning ALIAS pickahead_planning)
target_link_libraries(pickahead_planning PUBLIC pickahead::agent PRIVATE pickahead_warnings)

add_library(pickahead_planning_learned planning_models.cpp)
add_library(pickahead::planning_learned ALIAS pickahead_planning_learned)
target_link_libraries(pickahead_planning_learned PUBLIC pickahead::planning pickahead::agent_learned
                                                 pickahead::prediction_learned PRIVATE pickahead_warnings)
