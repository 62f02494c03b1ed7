pickahead_test(test_sim test_grasping.cpp test_shift.cpp test_scene.cpp test_actions.cpp test_rendering.cpp test_sleep.cpp test_picks.cpp
               test_state.cpp test_row3.cpp test_fidelity.cpp)
target_link_libraries(test_sim PRIVATE pickahead::sim Threads::Threads)
target_include_directories(test_sim PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# The checks every config schema must pass.
target_include_directories(test_sim PRIVATE ${PROJECT_SOURCE_DIR}/tests/core)
