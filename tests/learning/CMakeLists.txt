# LibTorch executables start slowly (~0.7 s): one process for the whole suite.
add_executable(test_learning test_learning.cpp test_transition_training.cpp test_transition_updates.cpp
                             test_training_configs.cpp test_collect_config.cpp test_data_parallel.cpp)
# The checks every config schema must pass.
target_include_directories(test_learning PRIVATE ${PROJECT_SOURCE_DIR}/tests/core)
target_link_libraries(test_learning PRIVATE GTest::gtest_main pickahead::learning pickahead::experiments_learned pickahead::sim
                                            pickahead_test_common pickahead_warnings)
target_compile_definitions(test_learning PRIVATE PICKAHEAD_EXECUTABLE="$<TARGET_FILE:pickahead>"
                                                 DATA_PARALLEL_WORKER="$<TARGET_FILE:data_parallel_worker>")
add_dependencies(test_learning pickahead data_parallel_worker)
add_test(NAME learning COMMAND test_learning --gtest_filter=-DataParallel.*)
# A guard against a hang, not a speed bound: on a loaded 2-core machine the suite takes over 10 minutes.
set_tests_properties(learning PROPERTIES TIMEOUT 1800)
# Data parallelism on its own: `ctest -R data_parallel` (it starts rank processes on 127.0.0.1).
add_test(NAME learning_data_parallel COMMAND test_learning --gtest_filter=DataParallel.*)
set_tests_properties(learning_data_parallel PROPERTIES TIMEOUT 120)

# One rank of the data-parallel tests (a process per rank: the random streams are per process).
add_executable(data_parallel_worker data_parallel_worker.cpp)
target_link_libraries(data_parallel_worker PRIVATE pickahead::learning pickahead_warnings)
# Its allreduce benchmark times the packed-tensor collective, an internal header of src/learning.
target_include_directories(data_parallel_worker PRIVATE ${PROJECT_SOURCE_DIR}/src/learning)

# Collectors and a trainer on one dataset, the PostgreSQL one on CTest's throwaway server.
add_executable(test_follow_training test_follow_training.cpp)
target_link_libraries(test_follow_training PRIVATE GTest::gtest_main pickahead::learning pickahead::sim pickahead_test_common
                                                   PostgreSQL::PostgreSQL pickahead_warnings)
target_compile_definitions(test_follow_training PRIVATE PICKAHEAD_EXECUTABLE="$<TARGET_FILE:pickahead>")
add_dependencies(test_follow_training pickahead)
add_test(NAME follow_training COMMAND test_follow_training)
set_tests_properties(follow_training PROPERTIES TIMEOUT 600 FIXTURES_REQUIRED postgres
                     ENVIRONMENT PICKAHEAD_TEST_POSTGRES_STATE=${PICKAHEAD_TEST_POSTGRES_STATE})
