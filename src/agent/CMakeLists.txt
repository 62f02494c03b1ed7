add_library(pickahead_agent baseline_policies.cpp)
add_library(pickahead::agent ALIAS pickahead_agent)
target_link_libraries(pickahead_agent PUBLIC pickahead::robot PRIVATE pickahead_warnings)
