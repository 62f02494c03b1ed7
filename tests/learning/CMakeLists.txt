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
