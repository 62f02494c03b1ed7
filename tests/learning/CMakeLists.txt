# LibTorch executables start slowly (~0.7 s): one process for the whole suite.
add_executable(test_learning test_learning.cpp test_transition_training.cpp test_transition_updates.cpp
                             test_training_configs.cpp)
# The checks every config schema must pass.
target_include_directories(test_learning PRIVATE ${PROJECT_SOURCE_DIR}/tests/core)
target_link_libraries(test_learning PRIVATE GTest::gtest_main pickahead::learning pickahead::experiments_learned pickahead::sim
                                            pickahead_warnings)
target_compile_definitions(test_learning PRIVATE PICKAHEAD_EXECUTABLE="$<TARGET_FILE:pickahead>")
add_dependencies(test_learning pickahead)
add_test(NAME learning COMMAND test_learning)
set_tests_properties(learning PROPERTIES TIMEOUT 600)

# Collectors and a trainer on one dataset, the PostgreSQL one on CTest's throwaway server.
add_executable(test_follow_training test_follow_training.cpp)
target_link_libraries(test_follow_training PRIVATE GTest::gtest_main pickahead::learning pickahead::sim pickahead_test_common
                                                   PostgreSQL::PostgreSQL pickahead_warnings)
target_compile_definitions(test_follow_training PRIVATE PICKAHEAD_EXECUTABLE="$<TARGET_FILE:pickahead>")
add_dependencies(test_follow_training pickahead)
add_test(NAME follow_training COMMAND test_follow_training)
set_tests_properties(follow_training PROPERTIES TIMEOUT 600 FIXTURES_REQUIRED postgres
                     ENVIRONMENT PICKAHEAD_TEST_POSTGRES_STATE=${PICKAHEAD_TEST_POSTGRES_STATE})
