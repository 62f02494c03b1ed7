pickahead_test(test_core test_types.cpp test_config.cpp test_config_schema.cpp test_provenance.cpp test_text.cpp
                         test_progress.cpp test_atomic_file.cpp test_resumable_results.cpp)
target_link_libraries(test_core PRIVATE pickahead::core)
